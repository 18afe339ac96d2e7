"""System identification as in section 3.2 (Figures 3-3 to 3-8): lock-in sweep, TF fit and time-domain check."""
from __future__ import annotations

import argparse
import sys

from twin import identify
from twin.io import run_dir, save_figure, write_atomic, write_json
from twin.scenes import SCENES, scene_name


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scene", action="append", help="scene(s) to identify (default: all three)")
    p.add_argument("--no-friction", action="store_true", help="bearing friction off (default on, as measured)")
    p.add_argument("--timestep", type=float, help="physics step for the sweeps [s] (default: the scene's)")
    p.add_argument("--out")
    args = p.parse_args(argv)
    scenes = args.scene or list(SCENES)
    setups = [identify.prepare_sweep(s, friction=not args.no_friction, timestep=args.timestep) for s in scenes]
    out = run_dir(args.out, "system_identification")
    results = {"friction": not args.no_friction, "scenes": {}, "partial": True}
    for scene, setup in zip(scenes, setups):
        name = scene_name(scene)
        ident = identify.identify(setup)
        report = identify.fit_report(ident)
        write_atomic(out / f"frf_{name}.csv", identify.frf_csv(ident["sweep"]))
        save_figure(identify.bode_figure(ident, f"{name}: lock-in sweep and fit"), out / f"bode_{name}.png")
        save_figure(identify.validation_figure(ident["validation"], name), out / f"validation_{name}.png")
        results["scenes"][name] = report
        write_json(out / "results.json", results)  # what is done so far survives an interruption
        print(f"{name}: poles {', '.join(f'{v:.2f}' for v in report['poles_hz'])} Hz, zeros "
              f"{', '.join(f'{v:.2f}' for v in report['zeros_hz'])} Hz, phase lag {report['phase_lag_deg']:.1f} deg, "
              f"model lead {report['validation']['lead_deg']:.1f} deg, NRMSE {report['validation']['nrmse']:.3f}")
    results["partial"] = False
    write_json(out / "results.json", results)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
