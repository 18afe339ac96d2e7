"""Disturbance current generation as in section 3.3 (Figure 3-10): OHT reference, ILC, open-loop replay."""
from __future__ import annotations

import sys

from twin.arguments import Parser, seed_value
from twin.cli import guarded
from twin.io import run_dir
from twin.scenes import scene_file, scene_name
from twin.studies import disturbance_generation


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__)
    p.add_argument("--scene", default="foup_xy", help="scene to learn on (default foup_xy)")
    p.add_argument("--reference-acc", help="a measured CSV time_s,acc_x_mps2[,acc_y_mps2] (default: synthetic)")
    p.add_argument("--seed", type=seed_value, default=0, help="seed of the synthetic reference (default 0)")
    p.add_argument("--method", default="acceleration", help="acceleration (section 3.3, the default) or displacement (App. D)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--out", help="output folder (default runs/disturbance_generation-<timestamp>/)")
    args = p.parse_args(argv)
    request = disturbance_generation.prepare(args.scene, reference_csv=args.reference_acc, seed=args.seed,
                                             method=args.method)
    out = run_dir(args.out, f"{disturbance_generation.NAME}-{scene_name(args.scene)}")
    result = disturbance_generation.study(request, out, progress=not args.quiet)
    result.report.update(scene_file(args.scene))  # which file ran, for a copy
    disturbance_generation.save(result, out)
    disturbance_generation.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
