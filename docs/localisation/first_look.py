"""A first look at localisation: one ensemble seed of a probe variant of the targeting preset,
planned five ways and every plan scored by the exact Kalman filter (`dao-host ensemble score`).

    cargo build --release -p dao-host
    python3 docs/localisation/first_look.py [GRID [RADIUS [SEED [exact]]]]   # defaults 41 15 1

With `exact`, the exact-factor plan is a row too (minutes at 41 x 41: the engine then carries
one column per kept eigenvalue of the prior, about one per cell).

Writes its scenarios and plans under target/localisation-first-look/gGRID/ and prints one line
per plan: the exact target variance at F, and what the scenario's 32-member ensemble believed.
"""
import copy
import json
import os
import subprocess
import sys

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
B = os.path.join(ROOT, "target", "release", "dao-host")
def sh(*a):
    r = subprocess.run([B, *a], capture_output=True, text=True)
    if r.returncode: print(r.stderr); raise SystemExit(1)
    return r.stdout
grid = int(sys.argv[1]) if len(sys.argv) > 1 else 41
radius = float(sys.argv[2]) if len(sys.argv) > 2 else 15.0
seed = int(sys.argv[3]) if len(sys.argv) > 3 else 1
d = os.path.join(ROOT, "target", "localisation-first-look", f"g{grid}"); os.makedirs(d, exist_ok=True)
sh("preset", "targeting", "--grid", str(grid), "-o", f"{d}/base.json")
s = json.load(open(f"{d}/base.json"))
# Probes of 1.5 cells at 41 x 41 (3.75 length units), a prior of correlation length 2 cells,
# a current of a quarter cell per step, and a forecast 80 steps after the plan.
for v in s["vehicles"]:
    v["sensor"] = {"probe": {"r0": 0.05, "sigma": 3.75}}
b = s["ensemble"]["builtin"]
b.update(length=5.0, current=[0.625, 0.0], diffusion=0.1, seed=seed)
s["horizon"]["forecast"] = s["horizon"]["steps"] + 80
def write(name, f):
    t = copy.deepcopy(s); f(t); json.dump(t, open(f"{d}/{name}.json", "w")); return f"{d}/{name}.json"
un = write("un32", lambda t: None)
lo = write("lo32", lambda t: t["ensemble"]["builtin"].update(localisation={"radius": radius}))
m128 = write("un128", lambda t: t["ensemble"]["builtin"].update(members=128))
ex = write("exact", lambda t: t["ensemble"]["builtin"].update(exact=True))
def diag(t):
    del t["ensemble"]; t["field"]["p0"] = {"uniform": 1.0}
dg = write("diag", diag)
zero = {"controls": [[[0.0, 0.0]] * s["horizon"]["steps"] for _ in s["vehicles"]]}
json.dump(zero, open(f"{d}/zero.json", "w"))
rows = [("no control", f"{d}/zero.json")]
plans = [("diagonal", dg), ("unlocalised 32", un), (f"localised 32 R={radius}", lo), ("unlocalised 128", m128)]
if len(sys.argv) > 4 and sys.argv[4] == "exact":
    plans.append(("exact factor", ex))
for name, sc in plans:
    out = f"{d}/{os.path.basename(sc)[:-5]}-plan.json"
    sh("plan", sc, "-o", out, "--precision", "f32", "--threads", "2")
    rows.append((name, out))
for name, plan in rows:
    r = json.loads(sh("ensemble", "score", un, "--controls", plan, "--json"))
    print(f"{name:28s} exact {r['exact_trace']:.4f}  (ensemble says {r['ensemble_trace']:.4f})", flush=True)
