"""The measurement of docs/localisation.md: the targeting preset planned six ways over five
ensemble seeds, every plan scored by the exact Kalman filter (`dao-host ensemble score`).

    cargo build --release -p dao-host
    python3 docs/localisation/report.py [GRID ...] [--seeds N] [--exact-minutes M]

GRID defaults to 41 and 61; the exact-factor plan (the planner over the prior's exact covariance
factor, one column per kept eigenvalue: about 28 s per evaluation at 41 x 41 on two threads) runs
only at 41 x 41, twice within M minutes each (default 15): from the preset's naive controls and
warm started from the seed-1 localised plan; the better of the two is the row's plan.

Plans, scores and pictures go under target/localisation-report/gGRID/ (a plan or a score that
exists is reused: delete the directory to start again); the tables are printed as markdown and written to
target/localisation-report/results.json.
"""
import copy
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
B = os.path.join(ROOT, "target", "release", "dao-host")
OUT = os.path.join(ROOT, "target", "localisation-report")


def sh(*a):
    r = subprocess.run([B, *a], capture_output=True, text=True)
    if r.returncode:
        print(r.stderr)
        raise SystemExit(1)
    return r.stdout


def args():
    grids, seeds, minutes, rest = [], 5, 15.0, sys.argv[1:]
    while rest:
        a = rest.pop(0)
        if a == "--seeds":
            seeds = int(rest.pop(0))
        elif a == "--exact-minutes":
            minutes = float(rest.pop(0))
        else:
            grids.append(int(a))
    return grids or [41, 61], seeds, minutes


def write(d, name, scenario):
    path = f"{d}/{name}.json"
    json.dump(scenario, open(path, "w"))
    return path


def plan(d, name, scenario, *extra, picture=False):
    """The plan of `scenario` (f32, two threads), reused if it exists."""
    out = f"{d}/{name}-plan.json"
    if not os.path.exists(out):
        pic = ["--picture", f"{d}/{name}.png"] if picture else []
        sh("plan", write(d, name, scenario), "-o", out, "--precision", "f32", "--threads", "2", *pic, *extra)
    return out


def score(d, scorer, plan_file):
    """The exact score of `plan_file`, kept beside it (`.score.json`) and reused."""
    kept = plan_file[:-5] + ".score.json"
    if os.path.exists(kept) and os.path.getmtime(kept) >= os.path.getmtime(plan_file):
        r = json.load(open(kept))
    else:
        r = json.loads(sh("ensemble", "score", scorer, "--controls", plan_file, "--json"))
        json.dump(r, open(kept, "w"))
    p = json.load(open(plan_file)) if "plan" in os.path.basename(plan_file) else {}
    # What the plan's own planner believed its variance to be (its model or ensemble).
    return {"variance": r["exact_trace"], "effort": r["effort"], "J": r["exact_trace"] + r["effort"],
            "believed": p.get("trace_term"), "iterations": p.get("iterations"), "status": p.get("status")}


def with_controls(s, plan_file):
    t = copy.deepcopy(s)
    controls = json.load(open(plan_file))["controls"]
    for v, u in zip(t["vehicles"], controls):
        v["controls"] = [c for step in u for c in step]
    return t


def grid_rows(grid, seeds, minutes):
    d = os.path.join(OUT, f"g{grid}")
    os.makedirs(d, exist_ok=True)
    sh("preset", "targeting", "--grid", str(grid), "-o", f"{d}/base.json")
    base = json.load(open(f"{d}/base.json"))
    steps = base["horizon"]["steps"]
    zero = f"{d}/zero.json"
    json.dump({"controls": [[[0.0, 0.0]] * steps for _ in base["vehicles"]]}, open(zero, "w"))
    unloc = copy.deepcopy(base)
    unloc["ensemble"]["builtin"]["localisation"] = None
    scorer = write(d, "scorer", unloc)
    diagonal = copy.deepcopy(base)
    del diagonal["ensemble"]
    rows = {"no control": [score(d, scorer, zero)] * seeds,
            "diagonal plan": [score(d, scorer, plan(d, "diag", diagonal))] * seeds}
    for name in ["unlocalised 32", "localised 32 (rule)", "unlocalised 128"]:
        rows[name] = []
    for seed in range(1, seeds + 1):
        un = copy.deepcopy(unloc)
        un["ensemble"]["builtin"]["seed"] = seed
        lo = copy.deepcopy(base)
        lo["ensemble"]["builtin"]["seed"] = seed
        many = copy.deepcopy(un)
        many["ensemble"]["builtin"]["members"] = 128
        first = seed == 1
        rows["unlocalised 32"].append(score(d, scorer, plan(d, f"un32-s{seed}", un, picture=first)))
        rows["localised 32 (rule)"].append(score(d, scorer, plan(d, f"lo32-s{seed}", lo, picture=first)))
        rows["unlocalised 128"].append(score(d, scorer, plan(d, f"un128-s{seed}", many)))
        print(f"g{grid} seed {seed} done", file=sys.stderr, flush=True)
    if grid == 41:
        exact = copy.deepcopy(base)
        exact["ensemble"]["builtin"]["exact"] = True
        limit = ["--time-limit", str(60 * minutes)]
        cold = score(d, scorer, plan(d, "exact-cold", exact, *limit))
        warm = score(d, scorer, plan(d, "exact-warm", with_controls(exact, f"{d}/lo32-s1-plan.json"), *limit))
        best = min(cold, warm, key=lambda r: r["J"])
        rows["exact-factor plan"] = [best] * seeds
        rows["exact-factor plan, cold start"] = [cold] * seeds
        rows["exact-factor plan, warm start"] = [warm] * seeds
    return rows


def mean(xs):
    return sum(xs) / len(xs)


def table(grid, rows):
    print(f"\n### {grid} x {grid}\n")
    print("| plan | exact J = variance + effort: mean (min..max over seeds) | exact variance | effort | variance its planner believed |")
    print("|---|---|---|---|---|")
    for name, rs in rows.items():
        j = [r["J"] for r in rs]
        believed = [r["believed"] for r in rs if r["believed"] is not None]
        said = f"{mean(believed):.3f}" if believed else "-"
        print(f"| {name} | {mean(j):.3f} ({min(j):.3f}..{max(j):.3f}) | {mean([r['variance'] for r in rs]):.3f} "
              f"| {mean([r['effort'] for r in rs]):.3f} | {said} |")
    un, lo, diag = rows["unlocalised 32"], rows["localised 32 (rule)"], rows["diagonal plan"]
    print(f"\nlocalised 32 against the diagonal plan: J {100 * (1 - mean([r['J'] for r in lo]) / diag[0]['J']):.0f} % lower")
    if "exact-factor plan" in rows:
        ex = rows["exact-factor plan"][0]["J"]
        closed = [(u["J"] - l["J"]) / (u["J"] - ex) for u, l in zip(un, lo)]
        print("gap from unlocalised 32 to the exact-factor plan closed by localised 32, per seed: "
              + ", ".join(f"{100 * c:.0f} %" for c in closed) + f" (mean {100 * mean(closed):.0f} %)")
        nc = rows["no control"][0]["J"]
        print(f"exact-factor plan against no control: J {100 * (1 - ex / nc):.0f} % lower")


def main():
    grids, seeds, minutes = args()
    results = {}
    for g in grids:
        results[g] = grid_rows(g, seeds, minutes)
        table(g, results[g])
    json.dump(results, open(os.path.join(OUT, "results.json"), "w"), indent=1)


if __name__ == "__main__":
    main()
