"""Hand-unit sensor study (future work 3): ideal, encoders 0.1-20 um, quadrant photodiode noise x bandwidth."""
from __future__ import annotations

import sys

from twin import harness
from twin.arguments import seed_value
from twin.cli import guarded
from twin.studies import sensor_models


def main(argv: list[str] | None = None) -> int:
    p = harness.scenario_parser(__doc__, gains=False)
    p.add_argument("--encoders-um", help="encoder resolutions [um] (comma-separated; default 0.1,1.25,5,20; "
                                         "1.25 is always run: the main controller's)")
    p.add_argument("--qpd-densities-nm", help="photodiode white-noise densities [nm/sqrt(Hz)] (default 1,10,100)")
    p.add_argument("--qpd-bandwidths-hz", help="photodiode front-end corners [Hz] (default 1000,5000)")
    p.add_argument("--qpd-order", type=int, default=1, choices=(1, 2), help="Butterworth order of the front end (default 1)")
    p.add_argument("--noise-seed", type=seed_value, default=0, help="seed of the photodiode noise (default 0)")
    args = p.parse_args(argv)
    sensors = sensor_models.grid(
        harness.parse_numbers(args.encoders_um, "--encoders-um", sensor_models.ENCODERS_M, 1e-6),
        harness.parse_numbers(args.qpd_densities_nm, "--qpd-densities-nm", sensor_models.QPD_DENSITIES_M_RTHZ, 1e-9),
        harness.parse_numbers(args.qpd_bandwidths_hz, "--qpd-bandwidths-hz", sensor_models.QPD_BANDWIDTHS_HZ),
        orders=(args.qpd_order,), seed=args.noise_seed)
    model, dist, out = harness.start(args, sensor_models.SCENE, "sensor_models")
    result = sensor_models.study(model, dist, out, sensors, noise_seed=args.noise_seed, progress=not args.quiet)
    sensor_models.save(result, out)
    sensor_models.print_summary(result)
    print(f"wrote {out}")
    return 0


if __name__ == "__main__":
    sys.exit(guarded(main))
