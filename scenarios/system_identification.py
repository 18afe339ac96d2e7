"""System identification as in section 3.2 (Figures 3-3 to 3-8): lock-in sweep, TF fit and time-domain check."""
from __future__ import annotations

import sys

from twin.arguments import Parser
from twin.cli import guarded
from twin.io import run_dir
from twin.studies import system_identification


def main(argv: list[str] | None = None) -> int:
    p = Parser(description=__doc__)
    p.add_argument("--scene", action="append", help="scene(s) to identify (default: all three)")
    p.add_argument("--no-friction", action="store_true", help="bearing friction off (default on, as measured)")
    p.add_argument("--timestep", type=float, help="physics step for the sweeps [s] (default: the scene's)")
    p.add_argument("--quiet", action="store_true", help="no progress bars")
    p.add_argument("--out", help="output folder (default runs/system_identification-<timestamp>/)")
    args = p.parse_args(argv)
    friction = not args.no_friction
    setups = system_identification.prepare(args.scene, friction=friction, timestep_s=args.timestep)
    out = run_dir(args.out, system_identification.NAME)
    result = system_identification.study(setups, out, friction=friction, done=system_identification.print_scene,
                                         progress=not args.quiet)
    system_identification.save(result, out)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
