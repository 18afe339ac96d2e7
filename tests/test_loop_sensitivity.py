"""loop_sensitivity: the shipped controllers' linear loops on a scene, written with their units."""

import pytest

from conftest import read_result, run_cli


def test_the_scenario_writes_each_loop_and_bodes_balance(tmp_path, capfd):
    """hand_unit_x, PID and DOBC on 80 frequencies: both loops stable, Bode's integral 0 (measured |error| <
    1e-6), the DOBC's deepest hand-unit cut in its band (measured 0.048x at 12.5 Hz) and its bulge above the 1.3x
    line (measured 1.88x at 41.8 Hz), the PID's below it (measured 1.17x at 17.5 Hz). Below the cut, where a
    vehicle's speed changes put their motion, both loops amplify too (measured: DOBC 1.23x at 3.5 Hz, PID 1.09x
    at 2.3 Hz), and the summary says so."""
    out = tmp_path / "o"
    proc = run_cli(capfd, "run", "loop_sensitivity", "--scene", "hand_unit_x", "--controllers", "pid,dobc",
                   "--points", "80", "--out", out)
    assert proc.returncode == 0, proc.stderr
    res = read_result(out / "results.json")
    assert len(res["f_hz"]) == 80 and res["axes"] == "x" and "foup_acc_mps2_per_a" not in res["open_loop"]
    for name, e in res["controllers"].items():
        assert e["max_abs_pole"] < 1.0 + 1e-9 and abs(e["bode_integral"] - e["unstable_log_sum"]) < 2e-6, name
        assert len(e["hand_unit"]["x"]["ratio"]) == 80 and e["stroke_m_per_a"]["x"]["max_m_per_a"] > 0
    dobc, pid = res["controllers"]["dobc"]["hand_unit"]["x"], res["controllers"]["pid"]["hand_unit"]["x"]
    assert 9.0 < dobc["min_at_hz"] < 15.0 and dobc["min_ratio"] < 0.1 and dobc["max_ratio"] > 1.3
    assert pid["max_ratio"] < 1.3
    for v in (dobc, pid):
        assert v["below_cut_at_hz"] < v["min_at_hz"] < v["above_cut_at_hz"]
        assert max(v["below_cut_max_ratio"], v["above_cut_max_ratio"]) == v["max_ratio"]
    assert 1.15 < dobc["below_cut_max_ratio"] < 1.3 and 2.0 < dobc["below_cut_at_hz"] < 5.0
    assert 1.04 < pid["below_cut_max_ratio"] < 1.15
    assert "below the cut 1.23x at 3.5 Hz" in proc.stdout
    assert (out / "loop_sensitivity.png").stat().st_size > 0 and "Bode integral" in proc.stdout


@pytest.mark.parametrize("args,needle", [
    (["--controllers", "mpc"], "--controllers"),
    (["--scene", "foup_x", "--controllers", "shaped_dobc"], "shaped_dobc"),
    (["--fmax", "6000"], "Nyquist"),
    (["--fmin", "5", "--fmax", "2"], "fmin"),
    (["--points", "1"], "--points"),
])
def test_bad_requests_are_refused_before_work(tmp_path, capfd, args, needle):
    out = tmp_path / "o"
    proc = run_cli(capfd, "run", "loop_sensitivity", *args, "--out", out)
    assert proc.returncode == 2 and needle in proc.stderr and not out.exists(), proc.stderr
