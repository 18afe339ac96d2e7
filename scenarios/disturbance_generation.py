"""Disturbance current generation as in section 3.3 (Figure 3-10): OHT reference, ILC, open-loop replay."""
from __future__ import annotations

import argparse
import sys

from sysid.csvio import current_csv_text, reference_csv_text
from sysid.reference import oht_reference
from twin import learn_disturbance as ld
from twin.io import run_dir, save_figure, write_atomic, write_json
from twin.scenes import load_model, scene_name


def main(argv: list[str] | None = None) -> int:
    p = argparse.ArgumentParser(description=__doc__)
    p.add_argument("--scene", default="foup_xy")
    p.add_argument("--reference-acc", help="a measured CSV time_s,acc_x_mps2[,acc_y_mps2] (default: synthetic)")
    p.add_argument("--seed", type=int, default=0, help="seed of the synthetic reference")
    p.add_argument("--method", default="acceleration", help="acceleration (section 3.3) or displacement (App. D)")
    p.add_argument("--out")
    args = p.parse_args(argv)
    name = scene_name(args.scene)
    out = run_dir(args.out, f"disturbance_generation-{name}")
    ref = args.reference_acc
    if ref is None:
        t, acc = oht_reference(args.seed, axes=ld.driven_axes(load_model(args.scene)))
        ref = write_atomic(out / "reference_acc.csv", reference_csv_text(t, acc))
    setup = ld.prepare_ilc(args.scene, ref, method=args.method)
    run = ld.run_ilc(setup)
    report = {**ld.ilc_report(run, name), "reference_csv": str(ref), "partial": False}
    write_atomic(out / "current.csv", current_csv_text(setup.t, run["result"].current_a))
    save_figure(ld.ilc_figure(run, f"{name}: {args.method} ILC"), out / "ilc.png")
    write_json(out / "results.json", report)
    for a, m in report["open_loop_replay"].items():
        print(f"{a}: NRMSE 1-30 Hz {m['nrmse_1_30hz']:.3f}, peak {100 * m['peak_error']:+.1f} %, hand unit "
              f"{1e6 * m['hand_unit_peak_m']:.0f} um")
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    from twin.cli import guarded

    sys.exit(guarded(main))
