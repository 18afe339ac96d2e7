"""MuJoCo's mj_step called from the compiled loop: the same run, sample for sample, as stepping from Python."""
import numpy as np
import pytest

from twin import closed_loop
from twin.closed_loop import run
from twin.design.tuning import twin_dobc
from twin.errors import DivergenceError
from twin.native_step import MJ_STEP, library_path
from twin.scenes import load_model


def test_the_mujoco_package_ships_the_library_the_loop_steps_with():
    assert library_path() is not None and MJ_STEP is not None


def _two_ways(monkeypatch, make):
    native = make()
    monkeypatch.setattr(closed_loop, "MJ_STEP", None)  # the loop then steps mj_step from Python
    python = make()
    monkeypatch.undo()
    return native, python


def test_compiled_stepping_gives_the_python_stepped_run_bit_for_bit(monkeypatch):
    """A two-axis DOBC run with poses every 100 samples: logs, poses and counts equal, not merely close."""
    model = load_model("foup_xy", friction=True)
    t = np.arange(3000) * model.opt.timestep
    cur = np.column_stack([0.8 * np.sin(2 * np.pi * 9 * t), 0.5 * np.sin(2 * np.pi * 7 * t)])
    native, python = _two_ways(monkeypatch, lambda: run(model, cur, twin_dobc(model, "xy"), axes="xy",
                                                          pose_every=100))
    for name in ("hand_unit", "moving_mass", "foup_acc", "control_current"):
        np.testing.assert_array_equal(getattr(native, name), getattr(python, name), err_msg=name)
    np.testing.assert_array_equal(native.extra["poses"]["xpos"], python.extra["poses"]["xpos"])
    assert native.end_stop_hits == python.end_stop_hits and native.saturation_fraction == python.saturation_fraction


def test_compiled_stepping_stops_a_runaway_at_the_same_sample(monkeypatch):
    model = load_model("hand_unit_x", friction=True)
    model.actuator_forcelimited[:] = 0
    model.actuator_ctrllimited[:] = 0
    huge = np.full((20000, 1), 1e5)  # A: far beyond any force limit
    messages = []
    for stepping in ("native", "python"):
        if stepping == "python":
            monkeypatch.setattr(closed_loop, "MJ_STEP", None)
        with pytest.raises(DivergenceError) as err:
            run(model, huge, None)
        messages.append(str(err.value))
    assert messages[0] == messages[1] and "hand_unit_pos_x" in messages[0]
