"""The chapter-4 claims of the twin's own controllers, on the twin with friction, through `oht-twin run` as a user
runs them.

The twin-tuned controllers (twin.design.tuning) were chosen on synthetic references of seeds 100-102 only; these
tests judge them on seed 0 (the scenarios' default) and on seeds no tuning or development run used.
"""

import pytest

from conftest import read_result, run_cli, scenario_parser
from twin.design.tuning import TUNING_SEEDS

UNSEEN = (20261213, 7)


def _results(tmp_path, capfd, scenario, seed):
    """``oht-twin run SCENARIO --seed SEED`` (in this process: the console script's entry point) and its
    ``results.json``."""
    out = tmp_path / f"{scenario}-{seed}"
    r = run_cli(capfd, "run", scenario, "--seed", seed, "--out", out)
    assert r.returncode == 0, r.stderr
    return read_result(out / "results.json")


#: measured reductions (1 - closed/open of the peak), one run per seed; each test holds them less 5 points
MEASURED_TESTBED = {0: {"dobc": 0.611, "pid": 0.353}, 7: {"dobc": 0.496, "pid": 0.201},
                    20261213: {"dobc": 0.612, "pid": 0.199}}
MEASURED_FOUP_XY = {0: {"hand_unit_x": 0.594, "hand_unit_y": 0.483, "foup_acc_x": 0.414, "foup_acc_y": 0.530},
                    7: {"hand_unit_x": 0.462, "hand_unit_y": 0.600, "foup_acc_x": 0.451, "foup_acc_y": 0.575},
                    20261213: {"hand_unit_x": 0.615, "hand_unit_y": 0.171, "foup_acc_x": 0.401, "foup_acc_y": 0.268}}
MARGIN = 0.05


def test_the_tuning_recipe_tunes_on_seeds_these_tests_do_not_judge_on():
    """``oht-twin run tune_dobc``, the recipe behind the shipped tuning, defaults to the tuning seeds, and none of
    them is a seed judged here."""
    seeds = scenario_parser("tune_dobc").get_default("seeds")
    assert [int(s) for s in seeds.split(",")] == list(TUNING_SEEDS)
    assert not set(UNSEEN + (0,)) & set(TUNING_SEEDS)


@pytest.mark.parametrize("seed", (0,) + UNSEEN)
@pytest.mark.slow
def test_dobc_cuts_the_largest_hand_unit_peak_more_than_pid(tmp_path, capfd, seed):
    res = _results(tmp_path, capfd, "testbed_pid_vs_dobc", seed)
    dobc, pid = res["metrics"]["hand_unit_x"]["reduction"], res["pid_metrics"]["hand_unit_x"]["reduction"]
    want = MEASURED_TESTBED[seed]
    assert dobc > want["dobc"] - MARGIN and pid > want["pid"] - MARGIN
    assert dobc - pid > 0.21  # measured 0.26 / 0.29 / 0.41
    assert res["metrics"]["end_stop_hits"] == 0 and res["pid_metrics"]["end_stop_hits"] == 0


@pytest.mark.parametrize("seed", (0,) + UNSEEN)
@pytest.mark.slow
def test_foup_xy_dobc_reduces_hand_unit_and_foup_peaks_in_both_axes_without_end_stop_impact(tmp_path, capfd, seed):
    res = _results(tmp_path, capfd, "foup_xy_dobc", seed)
    m = res["metrics"]
    for signal, measured in MEASURED_FOUP_XY[seed].items():
        assert m[signal]["reduction"] > measured - MARGIN, (signal, m[signal])
    assert m["end_stop_hits"] == 0
    assert max(m["moving_mass_stroke_peak_x"], m["moving_mass_stroke_peak_y"]) < 0.0112
    # nor a clamp impact: measured open loop 0 / 2 / 1 impacts (seeds 0 / 7 / 20261213, X up to 814 um of the 748 um
    # gap), the DOBC none (X at most 505 um)
    clamp = res["foup_clamp"]
    assert clamp["impacts"]["dobc"] == 0 and max(clamp["travel_peak_m"]["dobc"].values()) < 0.8 * clamp["gap_m"]["x"]
