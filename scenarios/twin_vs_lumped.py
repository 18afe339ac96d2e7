"""Twin vs lumped linear model in time: one force profile at small and large amplitude, friction off and on."""
from __future__ import annotations

import sys

from twin.arguments import Parser, check_duration, seed_value
from twin.cli import guarded
from twin.io import run_dir
from twin.scenes import load_model, scene_name
from twin.studies import twin_vs_lumped


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__)
    p.add_argument("--scene", default="foup_x", help="scene (default foup_x)")
    p.add_argument("--seed", type=seed_value, default=0, help="seed of the force profile (default 0)")
    p.add_argument("--duration", type=float, default=6.0, help="length of the force profile [s] (default 6)")
    p.add_argument("--quiet", action="store_true", help="no progress lines")
    p.add_argument("--out", help="output folder (default runs/twin_vs_lumped-<timestamp>/)")
    args = p.parse_args(argv)
    load_model(args.scene)  # a bad scene is refused before the folder is made
    check_duration(args.duration, 1.0)
    out = run_dir(args.out, f"{twin_vs_lumped.NAME}-{scene_name(args.scene)}")
    result = twin_vs_lumped.study(args.scene, duration_s=args.duration, seed=args.seed, progress=not args.quiet)
    twin_vs_lumped.print_summary(result)
    twin_vs_lumped.save(result, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
