"""Plan the paper's example with dao and plot the waypoints over the prior variance.

    python dao-python/examples/plot_plan.py                 # 41 x 41 grid, 120 steps: seconds
    python dao-python/examples/plot_plan.py --full          # the paper's 101 x 101, 300 steps
    python dao-python/examples/plot_plan.py --prior sum --beta 1 --out plan.png

Writes one PNG: the prior p0 with the initial (dashed) and planned (solid) paths, and the
forecast variance under the plan.
"""

import argparse
import pathlib

import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt  # noqa: E402

import dao  # noqa: E402


def main():
    parser = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    parser.add_argument("--full", action="store_true", help="the paper's full size (101 x 101, 300 steps)")
    parser.add_argument("--grid", type=int, default=41, help="grid points per side (default 41)")
    parser.add_argument("--steps", type=int, default=120, help="planned steps K = F (default 120)")
    parser.add_argument("--prior", choices=["uniform", "bumps", "sum"], default="bumps")
    parser.add_argument("--beta", type=float, default=0.1, help="the cameras' beta (0.1 wide, 1 narrow)")
    parser.add_argument("--precision", choices=["f32", "f64"], default="f32")
    parser.add_argument("--threads", type=int, default=2)
    parser.add_argument("--out", type=pathlib.Path, default=pathlib.Path("plan.png"), help="the PNG to write")
    args = parser.parse_args()
    grid, steps = (101, 300) if args.full else (args.grid, args.steps)

    scenario = dao.preset_paper(prior=args.prior, beta=args.beta, grid=grid, steps=steps)
    plan = dao.plan(scenario, precision=args.precision, threads=args.threads)
    print(
        f"{scenario}: {plan.status} after {plan.iterations} iterations, "
        f"J {plan.initial_cost:.6g} -> {plan.cost:.6g} (trace {plan.trace_term:.6g}, effort {plan.effort_term:.6g})"
    )

    side = 100.0  # the paper's domain is [0, 100]^2
    half = side / (grid - 1) / 2  # grid points sit at the pixels' centres
    extent = (-half, side + half, -half, side + half)
    fig, (left, right) = plt.subplots(1, 2, figsize=(12, 5.5), constrained_layout=True)
    for ax, field, title in ((left, plan.p0, "prior variance p0"), (right, plan.forecast, "forecast variance under the plan")):
        image = ax.imshow(field, origin="lower", extent=extent, cmap="viridis")
        fig.colorbar(image, ax=ax, shrink=0.85)
        for i in range(scenario.vehicles):
            ax.plot(*plan.initial_waypoints[i].T, "--", color="white", lw=1, alpha=0.8)
            ax.plot(*plan.waypoints[i].T, "-", lw=2, label=f"vehicle {i + 1}")
        ax.set(title=title, xlabel="x", ylabel="y", xlim=(0, side), ylim=(0, side), aspect="equal")
    left.legend(loc="upper right")
    fig.suptitle(
        f"paper example, {args.prior} prior, beta {args.beta}: {grid} x {grid} grid, K = F = {steps}; "
        f"J {plan.initial_cost:.5g} -> {plan.cost:.5g} ({plan.status})"
    )
    args.out.parent.mkdir(parents=True, exist_ok=True)
    fig.savefig(args.out, dpi=110)
    print(f"wrote {args.out}")


if __name__ == "__main__":
    main()
