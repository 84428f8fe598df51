"""The numpy/scipy peer of dao on the paper example: agreement checks and timings as JSON.

    python peer.py check --dao-eval EVAL.json [--prior bumps] [--beta 0.1] [--grid 101] [--steps 300]
    python peer.py bench [--runs 5] [--plan-runs 1] [--reference CASES.json] [--out PEER.json]
                         [--prior uniform|bumps|sum] [--beta B]

`check` compares J and dJ/du at the arc controls with the output of
`dao-host eval SCENARIO --precision f64 --json` for the same case and exits 1 if J differs by more
than 1e-10 relative or any gradient entry by more than 1e-8 of the gradient's largest entry.

`bench` times, for the six paper cases (priors uniform, bumps, sum x beta 0.1, 1; or those that
`--prior` and `--beta` select), the median of
`runs` evaluations of J and of J with its gradient (after one warm-up) by both evaluators of
`paper.py`, and a scipy L-BFGS-B plan from the arc controls (`maxcor` 20, every other option
scipy's default), and writes JSON. With `--reference` (a file
`{"cases": [{"prior", "beta", "cost", "gradient"}]}` of dao's f64 results at the arc controls, as
`dao-host bench --peer` writes it) each case also reports its agreement with dao.

numpy's BLAS is limited to one thread (the OPENBLAS/OMP/MKL thread variables are set to 1 unless
already set), so the evaluation timings compare one core with one core.
"""

import argparse
import json
import os
import platform
import statistics
import sys
import time

for _var in ("OPENBLAS_NUM_THREADS", "OMP_NUM_THREADS", "MKL_NUM_THREADS"):
    os.environ.setdefault(_var, "1")

import numpy as np  # noqa: E402
import scipy  # noqa: E402
from scipy.optimize import minimize  # noqa: E402

from paper import BETAS, PRIORS, Paper, arc_controls  # noqa: E402

#: Tolerances of the agreement check: J relative, gradient relative to its largest entry.
J_TOLERANCE = 1e-10
GRADIENT_TOLERANCE = 1e-8
#: L-BFGS-B's history length (scipy's default is 10).
MAXCOR = 20


def median_seconds(runs, work):
    """Median wall seconds of `runs` calls of `work` after one untimed warm-up."""
    work()
    times = []
    for _ in range(runs):
        start = time.perf_counter()
        work()
        times.append(time.perf_counter() - start)
    return statistics.median(times)


def agreement(paper, cost, gradient):
    """J's relative difference and the gradient's largest difference over its largest entry,
    between this peer (information form and step-major) and dao's `cost` and `gradient`."""
    u = arc_controls(paper.steps)
    dao_grad = np.asarray(gradient, dtype=np.float64)
    if dao_grad.shape != u.shape:
        raise ValueError(f"dao gradient: expected shape {u.shape}, got {dao_grad.shape}")
    scale = float(np.max(np.abs(dao_grad)))
    out = {}
    for name, evaluate in (("information", paper.evaluate), ("step_major", paper.evaluate_step_major)):
        j, g = evaluate(u)
        out[name] = {
            "cost": j,
            "cost_relative": abs(j - cost) / abs(cost),
            "gradient_relative": float(np.max(np.abs(g - dao_grad))) / scale,
        }
    out["agrees"] = all(
        v["cost_relative"] <= J_TOLERANCE and v["gradient_relative"] <= GRADIENT_TOLERANCE
        for v in (out["information"], out["step_major"])
    )
    return out


def plan(paper):
    """scipy's L-BFGS-B from the arc controls: wall seconds, iterations, evaluations, final J."""
    u0 = arc_controls(paper.steps)
    shape = u0.shape

    def fun(x):
        j, g = paper.evaluate(x.reshape(shape))
        return j, g.ravel()

    start = time.perf_counter()
    result = minimize(fun, u0.ravel(), jac=True, method="L-BFGS-B", options={"maxcor": MAXCOR})
    seconds = time.perf_counter() - start
    return {
        "seconds": seconds,
        "iterations": int(result.nit),
        "evaluations": int(result.nfev),
        "cost": float(result.fun),
        "success": bool(result.success),
        "message": str(result.message),
    }


def bench(args):
    """The `bench` command."""
    reference = {}
    if args.reference:
        with open(args.reference, encoding="utf-8") as f:
            for case in json.load(f)["cases"]:
                reference[(case["prior"], float(case["beta"]))] = case
    cases = []
    priors = [args.prior] if args.prior else PRIORS
    betas = [args.beta] if args.beta is not None else BETAS
    for prior in priors:
        for beta in betas:
            print(f"peer: {prior} beta {beta}", file=sys.stderr)
            paper = Paper(prior, beta, args.grid, args.steps)
            u = arc_controls(args.steps)
            row = {
                "prior": prior,
                "beta": beta,
                "cost": paper.evaluate(u, gradient=False)[0],
                "j_seconds": median_seconds(args.runs, lambda: paper.evaluate(u, gradient=False)),
                "gradient_seconds": median_seconds(args.runs, lambda: paper.evaluate(u)),
                "step_major_j_seconds": median_seconds(
                    args.runs, lambda: paper.evaluate_step_major(u, gradient=False)
                ),
                "step_major_gradient_seconds": median_seconds(args.runs, lambda: paper.evaluate_step_major(u)),
            }
            ref = reference.get((prior, beta))
            row["agreement"] = agreement(paper, ref["cost"], ref["gradient"]) if ref else None
            if args.plan_runs > 0:
                plans = [plan(paper) for _ in range(args.plan_runs)]
                last = dict(plans[-1])
                last["seconds"] = statistics.median(p["seconds"] for p in plans)
                row["plan"] = last
            else:
                row["plan"] = None
            cases.append(row)
    summary = {
        "python": platform.python_version(),
        "numpy": np.__version__,
        "scipy": scipy.__version__,
        "blas_threads": os.environ["OPENBLAS_NUM_THREADS"],
        "grid": args.grid,
        "steps": args.steps,
        "runs": args.runs,
        "plan_runs": args.plan_runs,
        "maxcor": MAXCOR,
        "cases": cases,
    }
    text = json.dumps(summary, indent=2) + "\n"
    if args.out:
        with open(args.out, "w", encoding="utf-8") as f:
            f.write(text)
    else:
        sys.stdout.write(text)
    failed = [c for c in cases if c["agreement"] is not None and not c["agreement"]["agrees"]]
    return 1 if failed else 0


def check(args):
    """The `check` command."""
    with open(args.dao_eval, encoding="utf-8") as f:
        dao = json.load(f)
    if dao.get("precision") != "f64":
        print("peer check: the dao evaluation must be --precision f64", file=sys.stderr)
        return 2
    paper = Paper(args.prior, args.beta, args.grid, args.steps)
    result = agreement(paper, dao["cost"], dao["gradient"])
    for name in ("information", "step_major"):
        r = result[name]
        print(
            f"peer {name}: J {r['cost']:.15e} (dao {dao['cost']:.15e}), "
            f"J rel. diff {r['cost_relative']:.2e} (<= {J_TOLERANCE:g}), "
            f"gradient max diff / max {r['gradient_relative']:.2e} (<= {GRADIENT_TOLERANCE:g})"
        )
    print("peer check: " + ("agrees with dao" if result["agrees"] else "DISAGREES with dao"))
    return 0 if result["agrees"] else 1


def main(argv=None):
    """Parses the command line and runs a command; returns the exit code."""
    parser = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    sub = parser.add_subparsers(dest="command", required=True)
    c = sub.add_parser("check", help="compare J and the gradient with dao's f64 eval JSON")
    c.add_argument("--dao-eval", required=True, help="output of dao-host eval --precision f64 --json")
    c.add_argument("--prior", choices=PRIORS, default="bumps")
    c.add_argument("--beta", type=float, default=0.1)
    b = sub.add_parser("bench", help="time the six paper cases and plan them with scipy")
    b.add_argument("--runs", type=int, default=5, help="repetitions per evaluation timing (median)")
    b.add_argument("--plan-runs", type=int, default=1, help="repetitions per plan (0 skips the plans)")
    b.add_argument("--reference", help="dao's f64 J and gradient per case, to check agreement")
    b.add_argument("--out", help="write the JSON here instead of stdout")
    b.add_argument("--prior", choices=PRIORS, help="only this prior (default: all three)")
    b.add_argument("--beta", type=float, help="only this beta (default: 0.1 and 1)")
    for p in (c, b):
        p.add_argument("--grid", type=int, default=101, help="points per side")
        p.add_argument("--steps", type=int, default=300, help="steps K = F")
    args = parser.parse_args(argv)
    if args.command == "bench" and (args.runs < 1 or args.plan_runs < 0):
        parser.error("--runs must be >= 1 and --plan-runs >= 0")
    try:
        return check(args) if args.command == "check" else bench(args)
    except (OSError, ValueError, KeyError) as e:
        print(f"peer: {e}", file=sys.stderr)
        return 2


if __name__ == "__main__":
    sys.exit(main())
