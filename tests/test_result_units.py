"""The units block of result files (twin/result_units.py): each key's unit read off its name, once."""
import json

from twin.io import write_results
from twin.result_units import (
    BEYOND_FLOOR,
    FLOOR,
    FLOOR_UP,
    REDUCTION,
    WORST_BEYOND_FLOOR,
    unit_of,
    units_block,
    unnamed,
    with_units,
)


def test_contract_signals_and_named_units_are_read_off_the_keys():
    # the contract (twin.metrics): hand-unit displacement [m], FOUP acceleration [m/s^2], magnet stroke [m]
    assert unit_of("hand_unit_x") == unit_of("moving_mass_stroke_peak_y") == "m"
    assert unit_of("foup_acc_y") == "m/s^2"
    assert unit_of("reduction") == unit_of("foup_reduction_worst") == REDUCTION
    cases = {"wall_s": "s", "chunk_wall_s_sum": "s", "dobc_peak_um": "um", "poles_hz": "Hz", "q_rad_s": "rad/s",
             "phase_lag_deg_p10_p90": "deg", "rms_db_vs_thesis": "dB", "thesis_gain_to_m_per_A_db": "dB",
             "needed_ns_per_axis": "N s", "force_peak_n": "N", "current_peak_a": "A", "us_per_sim_sample": "us",
             "draws_per_min": "1/min", "kp_hu": "A/m", "rms_error_mps2": "m/s^2", "yaw_peak_rad": "rad",
             "end_stop_hits": "count", "iterations": "count", "nrmse_1_30hz": "1 (a ratio)",
             "saturation_fraction": "1 (a ratio)", "body_mass:foup": "1 (factor of the nominal value)",
             # a seed names a draw, a number of seeds counts them
             "seed": "an integer (a seed)", "impact_seeds": "an integer (a seed)", "n_seeds": "count"}
    assert {k: unit_of(k) for k in cases} == cases
    assert unit_of("banana") is None and unit_of("label") is None


def test_the_block_lists_what_a_result_holds_and_axes_take_their_parents_unit():
    res = {"scene": "foup_x", "metrics": {"hand_unit_x": {"open_loop_peak": 1e-3, "reduction": 0.3}},
           "reduction": {"x": 0.2, "y": 0.1}, "wall_s": [1.0, 2.0], "ok": True, "banana": 3}
    block = units_block(res)
    assert block == {"open_loop_peak": "the signal's own unit (m or m/s^2)", "reduction": REDUCTION, "wall_s": "s"}
    assert unnamed(res) == ["banana"]  # a bool is not a number; "x" / "y" count for "reduction"
    assert list(with_units(res))[0] == "units" and with_units({"units": {"stale": "m"}, "t_s": 1.0})["units"] == \
        {"t_s": "s"}


def test_result_files_are_written_with_their_units_first(tmp_path):
    path = write_results(tmp_path / "results.json", {"runs": {"open_loop": {"foup_acc_x": 2.0}}, "partial": False})
    data = json.loads(path.read_text())
    assert list(data) == ["units", "runs", "partial"] and data["units"] == {"foup_acc_x": "m/s^2"}


def test_a_signal_under_a_reduction_is_that_reduction_and_a_count_gives_a_list_no_unit():
    """``reductions.foup_acc_x`` is a reduction, ``runs.dobc.foup_acc_x`` a peak in m/s^2; the records of a
    list under a count (``iterations``) take no unit from it."""
    res = {"runs": {"dobc": {"foup_acc_x": 0.3}}, "summary": {"reductions": {"foup_acc_x": {"p5": 0.2}}},
           "iterations": [{"lp_shape": [3, 9], "mystery": 1.5}]}
    assert units_block(res) == {"foup_acc_x": "m/s^2", "reductions": REDUCTION, "lp_shape": "count"}
    assert unnamed(res) == ["mystery"]
    nominal = {"nominal_reductions": {"0": {"foup_acc_x": 0.4}}}
    assert units_block(nominal) == {"nominal_reductions": REDUCTION}
    # a factor above a signal (a Monte Carlo draw) does not make its peak a factor
    assert units_block({"body_mass:foup": {"foup_acc_x": 0.3}}) == {"foup_acc_x": "m/s^2"}
    assert unit_of("per_axis") is None and unit_of("needed_ns_per_axis") == "N s"


def test_a_signal_under_the_open_loops_floor_is_a_ratio_of_its_peak_and_its_nudged_peak_keeps_its_unit():
    """The robustness study's rows: ``floor.foup_acc_x`` and ``beyond_floor.foup_acc_x`` are ratios of the peak,
    ``nudged_max.foup_acc_x`` a peak in m/s^2; an input named like a frequency does not give its numbers Hz."""
    row = {"open_loop_floor": {"floor": {"foup_acc_x": 0.1}, "floor_up": {"hand_unit_x": 0.05},
                               "nudged_max": {"foup_acc_x": 2.0}},
           "controllers": {"dobc": {"beyond_floor": {"foup_acc_x": 0.3}}},
           "summary": {"dobc": {"worst_beyond_floor": {"hand_unit_x": 0.2}}}}
    block = units_block({"families": {"slow": {"sine_2hz": row}}})
    assert block == {"floor": FLOOR, "floor_up": FLOOR_UP, "foup_acc_x": "m/s^2", "beyond_floor": BEYOND_FLOOR,
                     "worst_beyond_floor": WORST_BEYOND_FLOOR}
