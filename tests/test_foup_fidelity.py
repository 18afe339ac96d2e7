"""``oht-twin run foup_fidelity``: the twin's FOUP beside the thesis' Figures 4-9, 4-11, 4-12 and eq 5.1."""

import numpy as np
import pytest

from conftest import read_result, run_cli
from controllers.constants import FOUP_FIGURES, FOUP_PULSE_WIDTH_S
from twin.metrics import pulse_width_s


def test_pulse_width_of_a_half_sine_is_its_duration():
    """A 20 ms half sine of 6 m/s^2 gives its duration back (analytic: pi dv / (2 A) = T); riding on a 1 Hz
    sway of 0.3 m/s^2 against it the lobe carries a little less velocity (measured
    19.6 ms)."""
    dt = 1e-4
    t = np.arange(0, 1.0, dt)
    on = (t >= 0.6) & (t < 0.62)
    pulse = np.where(on, 6.0 * np.sin(np.pi * (t - 0.6) / 0.02), 0.0)
    assert pulse_width_s(t, pulse) == pytest.approx(0.02, rel=1e-3)
    assert pulse_width_s(t, pulse + 0.3 * np.sin(2 * np.pi * t)) == pytest.approx(0.02, rel=0.04)


def test_eq_5_1_pulse_is_19_8_ms():
    assert FOUP_PULSE_WIDTH_S == pytest.approx(np.pi * 0.077 / (2 * 6.11))
    assert FOUP_PULSE_WIDTH_S == pytest.approx(0.0198, abs=1e-4)


@pytest.mark.slow
def test_scenario_reports_each_figure_beside_the_thesis(tmp_path, capfd):
    out = tmp_path / "ff"
    r = run_cli(capfd, "run", "foup_fidelity", "--seeds", "0", "--kinds", "joint-rings", "--quiet", "--out", out)
    assert r.returncode == 0, r.stderr
    res = read_result(out / "results.json")
    assert res["partial"] is False
    assert (out / "foup_fidelity.png").stat().st_size > 10_000
    assert set(res["summary"]) == set(FOUP_FIGURES)
    for fig, spec in FOUP_FIGURES.items():
        for a, v in spec["axes"].items():
            th = res["thesis"][fig][a]
            assert th["ratio_per_s2"] == pytest.approx(v["foup_acc_mps2"][0] / v["hand_unit_m"][0])
            assert th["foup_reduction"] == pytest.approx(1 - v["foup_acc_mps2"][1] / v["foup_acc_mps2"][0])
            row = res["figures"][fig]["kinds"]["joint-rings"]["seed 0"][a]
            assert row["ratio_per_s2"] == pytest.approx(row["foup_peak_mps2"] / row["hand_unit_peak_m"])
            # seed 0 keeps the FOUP inside its clamp gap: the clamp isolates, so the FOUP shows less than a
            # FOUP bolted to the hand unit would (measured: 490-1350 against 4940-6190 1/s^2, at most 0.22 of it)
            assert row["ratio_per_s2"] < 0.5 * row["rigid_ratio_per_s2"]
            s = res["summary"][fig][a]["joint-rings"]["ratio_per_s2"]
            assert s["median"] == row["ratio_per_s2"]
            assert s["within_goal"] == (abs(s["median"] / th["ratio_per_s2"] - 1) <= res["goal_tolerance"])
    # every stop the study ran with is in the results
    assert res["clamp_stops"]["foup_x"]["x"]["contact_s"] == pytest.approx(FOUP_PULSE_WIDTH_S, rel=1e-4)
    assert "4-12" in r.stdout and "thesis" in r.stdout


@pytest.mark.parametrize("kinds", ["joint-rings,", "joint-rings,,broadband", "bogus"])
def test_a_kind_list_with_an_empty_or_unknown_name_is_refused_before_any_work(tmp_path, capfd, kinds):
    """As --seeds refuses "1,,2": a stray comma is a typo to say, not to drop."""
    r = run_cli(capfd, "run", "foup_fidelity", "--kinds", kinds, "--out", tmp_path / "never")
    assert r.returncode == 2 and f"--kinds {kinds!r}: each must be one of" in r.stderr
    assert not (tmp_path / "never").exists()
