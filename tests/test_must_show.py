"""The chapter-4 claims of the twin's own controllers, on the twin with friction, through `oht-twin run` as a user
runs them.

The twin-tuned controllers (twin.design.tuning) were chosen on synthetic references of seeds 100-102 only; these
tests judge them on seed 0 (the scenarios' default) and on seeds no tuning or development run used.
"""
import subprocess
import sys

import pytest

from conftest import ROOT, read_result
from twin.design.tuning import TUNING_SEEDS

UNSEEN = (20261213, 7)


def _results(tmp_path, scenario, seed):
    out = tmp_path / f"{scenario}-{seed}"
    r = subprocess.run([sys.executable, "-m", "twin.cli", "run", scenario, "--seed", str(seed), "--out", str(out)],
                       cwd=ROOT, capture_output=True, text=True)
    assert r.returncode == 0, r.stderr
    return read_result(out / "results.json")


def test_judged_on_references_the_tuning_never_saw():
    assert not set(UNSEEN + (0,)) & set(TUNING_SEEDS)


@pytest.mark.parametrize("seed", (0,) + UNSEEN)
@pytest.mark.slow
def test_dobc_cuts_the_largest_hand_unit_peak_more_than_pid(tmp_path, seed):
    res = _results(tmp_path, "testbed_pid_vs_dobc", seed)
    dobc, pid = res["metrics"]["hand_unit_x"]["reduction"], res["pid_metrics"]["hand_unit_x"]["reduction"]
    assert dobc > pid > 0.0
    assert res["metrics"]["end_stop_hits"] == 0 and res["pid_metrics"]["end_stop_hits"] == 0


@pytest.mark.parametrize("seed", (0,) + UNSEEN)
@pytest.mark.slow
def test_foup_xy_dobc_reduces_hand_unit_and_foup_peaks_in_both_axes_without_end_stop_impact(tmp_path, seed):
    res = _results(tmp_path, "foup_xy_dobc", seed)
    m = res["metrics"]
    for signal in ("hand_unit_x", "hand_unit_y", "foup_acc_x", "foup_acc_y"):
        assert m[signal]["reduction"] > 0.1, (signal, m[signal])
    assert m["end_stop_hits"] == 0
    assert max(m["moving_mass_stroke_peak_x"], m["moving_mass_stroke_peak_y"]) < 0.0112
