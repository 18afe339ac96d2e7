"""Twin vs lumped linear model in time: one force profile at small and large amplitude, friction off and on."""
from __future__ import annotations

import argparse
import sys

from twin import compare
from twin.io import run_dir, save_figure, write_json
from twin.scenes import load_model, scene_name


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scene", default="foup_x")
    p.add_argument("--seed", type=int, default=0)
    p.add_argument("--duration", type=float, default=6.0, help="[s]")
    p.add_argument("--out")
    args = p.parse_args(argv)
    load_model(args.scene)
    name = scene_name(args.scene)
    out = run_dir(args.out, f"twin_vs_lumped-{name}")
    td = compare.time_domain_comparison(args.scene, duration_s=args.duration, seed=args.seed)
    summary = compare.time_domain_summary(td)
    print(f"{'case':<26} {'force peak [N]':>14} {'twin peak [um]':>15} {'lumped peak [um]':>17} {'NRMSE':>7}")
    for k, c in summary.items():
        print(f"{k:<26} {c['force_peak_n']:>14.1f} {c['twin_peak_m'] * 1e6:>15.1f} {c['lumped_peak_m'] * 1e6:>17.1f}"
              f" {c['nrmse']:>7.3f}")
    save_figure(compare.time_figure(td, f"{name}: twin vs lumped model"), out / "time_domain.png")
    write_json(out / "results.json", {"scene": name, "seed": args.seed, "cases": summary, "partial": False})
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
