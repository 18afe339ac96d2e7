"""Beyond the thesis: the shaped DOBC (LP-trained cancellation filter), and a Kalman filter estimating the FOUP's
acceleration from the allowed sensors with LQG on it, against the twin DOBC and the LP bound.

Main controller: the shaped DOBC (``twin.design.tuning.twin_shaped_dobc``, the filter shipped for ``scene_foup_xy``
or ``--filter`` from ``oht-twin run train_shaped_dobc``). The LQG run keeps the Kalman filter's FOUP estimate
(future work 5)."""
from __future__ import annotations

import sys

from twin import harness
from twin.cli import guarded
from twin.design import filters
from twin.scenes import load_model
from twin.studies import foup_xy_advanced


def main(argv: list[str] | None = None) -> int:
    p = harness.scenario_parser(__doc__, gains=False)
    p.add_argument("--no-bound", action="store_true", help="skip the optimal-bound LP (~1 min)")
    p.add_argument("--filter", help="a shaped-DOBC filter JSON (default: the one shipped for scene_foup_xy)")
    args = p.parse_args(argv)
    path = args.filter or filters.SHIPPED_FILTER
    shaping = filters.read_filter(path)
    filters.require_fit(shaping, load_model(foup_xy_advanced.SCENE), "xy", f"--filter {args.filter}",
                        filters.filter_actuator(path))
    model, dist, out = harness.start(args, foup_xy_advanced.SCENE, "foup_xy_advanced")
    result = foup_xy_advanced.study(model, dist, out, shaping=shaping, filter_path=path, accel_seed=args.seed,
                                    bound=not args.no_bound)
    foup_xy_advanced.save(result, out)
    foup_xy_advanced.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
