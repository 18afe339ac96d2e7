"""loop_sensitivity: the shipped controllers' linear loops on a scene, and a controller file's, written with their
units."""

import numpy as np
import pytest

from conftest import read_result, run_cli
from twin.design.controller_set import choose
from twin.design.tuning import SHIPPED
from twin.errors import InputError


def test_the_scenario_writes_each_loop_and_bodes_balance(tmp_path, capfd):
    """hand_unit_x, PID and DOBC on 80 frequencies: both loops stable, Bode's integral 0 (measured |error| <
    1e-6), the DOBC's deepest hand-unit cut in its band (measured 0.048x at 12.5 Hz) and its bulge above the 1.3x
    line (measured 1.88x at 41.8 Hz), the PID's below it on the grid (measured 1.17x at 17.5 Hz). Below the cut,
    where a vehicle's speed changes put their motion, both loops amplify too (measured: DOBC 1.23x at 3.5 Hz, PID
    1.09x at 2.3 Hz), and the summary says so; and at the yaw, between the grid's points, more."""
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
    # between the grid's points, at the loops' nearly undamped yaw (0.684 Hz, zeta 2.3e-5 / 1.6e-4): the DOBC
    # 7.40x, the PID 1.42x (measured), above the 1.3x line the grid keeps the PID under; never less than the grid
    # shows near the mode, and a steady state that takes hours (DOBC) to build
    f = np.asarray(res["f_hz"])
    for name, floor in (("dobc", 6.0), ("pid", 1.3)):
        pk, mode = res["controllers"][name]["least_damped_peak"], res["controllers"][name]["least_damped_mode"]
        v = pk["signals"]["hand_unit"]["x"]
        near = np.abs(f - mode["f_hz"]) < 0.05
        assert v["ratio"] > floor and abs(v["at_hz"] - mode["f_hz"]) < 1e-3
        assert v["ratio"] >= max(np.asarray(res["controllers"][name]["hand_unit"]["x"]["ratio"])[near], default=0)
    assert res["controllers"]["dobc"]["least_damped_peak"]["build_up_s"] > 3600
    assert "at that mode, between the grid's points" in proc.stdout


MY_DOBC = """
from twin.design.tuning import twin_dobc

NAME = "my_dobc"


def make(model, axes):
    return twin_dobc(model, axes)
"""

IDLE = """
import numpy as np


class Idle:
    def reset(self, batch):
        pass

    def step(self, x_hu, x_mm):
        return np.zeros((1, 1))


def make(model, axes):
    return Idle()
"""


def test_a_controller_file_that_returns_a_shipped_class_is_analysed_as_the_shipped_one(tmp_path, capfd):
    """A file whose make() returns the twin DOBC at its shipped tuning: its loop is the shipped DOBC's, number for
    number, beside it under its own NAME (``--controllers`` may then be left empty)."""
    path = tmp_path / "my_dobc.py"
    path.write_text(MY_DOBC)
    runs = {}
    for controllers in ("dobc", ""):
        out = tmp_path / f"o{len(runs)}"
        proc = run_cli(capfd, "run", "loop_sensitivity", "--scene", "hand_unit_x", "--controllers", controllers,
                       "--controller-file", path, "--points", "40", "--out", out)
        assert proc.returncode == 0, proc.stderr
        runs[controllers] = read_result(out / "results.json")["controllers"]
    assert list(runs["dobc"]) == ["dobc", "my_dobc"] and list(runs[""]) == ["my_dobc"]
    assert runs["dobc"]["my_dobc"] == runs["dobc"]["dobc"] == runs[""]["my_dobc"]
    assert "my_dobc:" in proc.stdout


#: valid MuJoCo, but no testbed: no actuation or control VCA
PENDULUM = """<mujoco><worldbody><body><joint name="swing" type="hinge"/><geom size="0.1" mass="1"/></body>
</worldbody></mujoco>"""


@pytest.mark.parametrize("args,needle", [
    (["--controllers", "mpc"], "--controllers"),
    (["--scene", "foup_x", "--controllers", "shaped_dobc"], "shaped_dobc"),
    (["--fmax", "6000"], "Nyquist"),
    (["--fmin", "5", "--fmax", "2"], "fmin"),
    (["--points", "1"], "--points"),
    (["--scene", "hand_unit_x", "--controllers", "pid", "--controller-file", "idle.py"], "Idle has no linear law"),
    (["--scene", "hand_unit_x", "--controllers", "pid", "--controller-file", "pid.py"], "would hide the shipped"),
    (["--scene", "hand_unit_x", "--controllers", "lqg"], "its design needs the FOUP's accelerometer"),
    (["--scene", "pendulum.xml", "--controllers", "pid"], "has no disturbance_x actuator; a closed loop needs"),
])
def test_bad_requests_are_refused_before_work(tmp_path, capfd, args, needle):
    (tmp_path / "pendulum.xml").write_text(PENDULUM)
    (tmp_path / "idle.py").write_text(IDLE)
    (tmp_path / "pid.py").write_text(MY_DOBC.replace('NAME = "my_dobc"', 'NAME = "pid"'))
    args = [str(tmp_path / a) if a.endswith((".py", ".xml")) else a for a in args]
    out = tmp_path / "o"
    proc = run_cli(capfd, "run", "loop_sensitivity", *args, "--out", out)
    assert proc.returncode == 2 and needle in proc.stderr and not out.exists(), proc.stderr


def test_the_default_controllers_are_those_that_fit_the_scene():
    """Without ``--controllers`` every shipped controller runs, but the shaped DOBC only on the scene its filter
    was trained for and the LQG only on a scene with a FOUP (its design model reads the FOUP's accelerometer);
    asked for by name elsewhere each is refused, as an unknown name or none at all is."""
    assert choose(None, "foup_xy") == list(SHIPPED)
    assert choose(None, "foup_x") == [c for c in SHIPPED if c != "shaped_dobc"]
    assert choose(None, "hand_unit_x") == [c for c in SHIPPED if c not in ("shaped_dobc", "lqg")]
    with pytest.raises(InputError, match="its design needs the FOUP's accelerometer"):
        choose("lqg", "hand_unit_x")
    assert choose("pid, dobc", "foup_x") == ["pid", "dobc"] and choose("", "foup_x", ["mine.py"]) == []
    for text, needle in (("shaped_dobc", "filter is for foup_xy"), ("mpc", "each must be one of"),
                         ("", "leaves every shipped controller out, and no --controller-file")):
        with pytest.raises(InputError, match=needle):
            choose(text, "foup_x")
