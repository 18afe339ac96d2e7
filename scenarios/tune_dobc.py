"""Grid search of the twin DOBC's settings on tuning references only (how twin/tuning.py was chosen)."""
from __future__ import annotations

import argparse
import sys

from twin import experiment, tune
from twin.io import run_dir, save_figure, write_json
from twin.tuning import TUNING_SEEDS

#: the default grid: around the shipped values (twin/tuning.py)
GRID = ["centring_hz=3,4,5.5", "q_rad_s=300,500", "observer_gain=0.6,0.8,1.0"]


def figure(ranked: list[dict]):
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    fig, ax = plt.subplots(figsize=(10, 0.3 * len(ranked) + 1.5))
    labels = [", ".join(f"{k}={v:g}" for k, v in r["point"].items()) or "shipped" for r in ranked]
    worst = [0.0 if r["score"] is None else 100 * r["score"] for r in ranked]
    colors = ["tab:red" if r["score"] is None else "tab:green" for r in ranked]
    ax.barh(range(len(ranked)), worst, color=colors)
    ax.set_yticks(range(len(ranked)), labels, fontsize=7)
    ax.invert_yaxis()
    ax.set_xlabel("worst peak reduction over signals and tuning references [%] (red: an end-stop hit)")
    ax.grid(True, axis="x", alpha=0.3)
    fig.tight_layout()
    return fig


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scene", default="foup_xy")
    p.add_argument("--seeds", default=",".join(map(str, TUNING_SEEDS)), help="tuning references (comma-separated)")
    p.add_argument("--grid", action="append", help=f"NAME=V1,V2 (repeat; default {' '.join(GRID)})")
    p.add_argument("--duration", type=float, help="[s] of each reference to use (default: all)")
    p.add_argument("--out")
    args = p.parse_args(argv)
    grid = tune.parse_grid(args.grid or GRID)
    seeds = experiment.parse_seeds(args.seeds)
    from twin.scenes import load_model, scene_name

    model = load_model(args.scene, friction=True)
    plans = [experiment.plan_disturbance(args.scene, seed=s, duration_s=args.duration) for s in seeds]
    out = run_dir(args.out, f"tune_dobc-{scene_name(args.scene)}")
    info = {"scene": args.scene, "seeds": seeds, "grid": grid}
    cases = []
    from twin.closed_loop import run

    for seed, plan in zip(seeds, plans):
        dist = plan.realize()
        cases.append(tune.Case(seed, dist.current_a, experiment.peaks(run(model, dist.current_a, None, axes=dist.axes))))
    axes = plans[0].axes

    def partial(rows):
        write_json(out / "results.json", {**info, "ranked": tune.ranked(rows), "partial": True})

    ranked = tune.search(model, axes, cases, grid, on_row=partial)
    write_json(out / "results.json", {**info, "best": ranked[0], "ranked": ranked, "partial": False})
    save_figure(figure(ranked), out / "tune_dobc.png")
    print(f"{'score':>7}  point")
    for r in ranked[:10]:
        print(("   hit " if r["score"] is None else f"{100 * r['score']:>6.1f}%") + f"  {r['point']}")
    best = ranked[0]
    print(f"best: {best['point']} (worst reduction "
          + ("- : every point hit an end stop" if best["score"] is None else f"{100 * best['score']:.1f} %")
          + f" over {len(seeds)} references)")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
