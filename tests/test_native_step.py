"""MuJoCo's mj_step called from the compiled loop, and a controller's own law called from Python around the
compiled step and measurement: the same run, sample for sample, as stepping everything from Python."""
import numpy as np
import pytest

from twin import closed_loop
from twin.closed_loop import run
from twin.design.tuning import twin_dobc
from twin.errors import DivergenceError
from twin.native_step import MJ_STEP, library_path
from twin.scenes import load_model
from twin.sensors import MeasurementModel, PositionSensor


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


class _OwnLaw:
    """A controller of a user's own, stepped from Python: a PD on what it reads (the hand unit, the magnet and
    the accelerometer) and on the change of the hand-unit array it kept from before, and a memory of every
    reading it got."""

    reads_acceleration = True

    def __init__(self, gain: float):
        self.gain = gain

    def reset(self, batch):
        self.seen = []
        self.kept = np.zeros((1, 2))

    def step(self, x_hu, x_mm, a_hu):
        self.seen.append(np.concatenate([x_hu, x_mm, a_hu], axis=1).copy())
        # it keeps the array it was handed, not a copy: what that array holds later is part of the loop's contract
        out = -self.gain * x_hu - 40.0 * x_mm - 0.02 * a_hu + 2e3 * (x_hu - self.kept)
        self.kept = x_hu
        return np.clip(out, -3.0, 3.0)


def test_a_law_of_your_own_around_the_compiled_step_is_the_python_loop_bit_for_bit():
    """Two axes, a noisy filtered hand-unit sensor, three samples of loop delay, the accelerometer read, poses
    kept: the compiled step and measurement around the law's own ``step`` (``compiled=True``, the default) and the
    loop all in Python (``compiled=False``) give the same logs, poses and readings, not merely close."""
    model = load_model("foup_xy", friction=True)
    t = np.arange(2500) * model.opt.timestep
    cur = np.column_stack([0.8 * np.sin(2 * np.pi * 9 * t), 0.5 * np.sin(2 * np.pi * 4 * t)])
    kw = dict(axes="xy", pose_every=250, sensor=PositionSensor.quadrant_photodiode(30e-9, 1000.0, seed=3),
              measurement=MeasurementModel(model, seed=4, delay_samples=3))
    laws = _OwnLaw(400.0), _OwnLaw(400.0)
    compiled, python = (run(model, cur, law, compiled=c, **kw) for law, c in zip(laws, (True, False)))
    assert np.abs(compiled.control_current).max() > 0.1  # the law acts
    for name in ("hand_unit", "moving_mass", "foup_acc", "control_current", "clamp_travel"):
        np.testing.assert_array_equal(getattr(compiled, name), getattr(python, name), err_msg=name)
    np.testing.assert_array_equal(compiled.extra["measured_hand_unit"], python.extra["measured_hand_unit"])
    for name in ("xpos", "xquat"):
        np.testing.assert_array_equal(compiled.extra["poses"][name], python.extra["poses"][name], err_msg=name)
    for a, b in zip(compiled.extra["poses"]["tendons"], python.extra["poses"]["tendons"]):
        assert all(np.array_equal(u, v) for u, v in zip(a, b))
    np.testing.assert_array_equal(np.concatenate(laws[0].seen), np.concatenate(laws[1].seen))
    # until the first reading arrives (3 samples) the law reads the plant at rest
    assert np.all(np.concatenate(laws[0].seen[:3])[:, :2] == 0.0)


@pytest.mark.parametrize("disturbance_a, current_a, match", [
    (1e5, 0.0, "hand_unit_pos_x"), (0.0, np.nan, "non-finite current"),
    (0.0, np.zeros((1, 2)), r"returned ndarray of shape \(1, 2\) at t = 0.0100 s")])
def test_a_law_of_your_own_stops_where_the_python_loop_stops(disturbance_a, current_a, match):
    """A hand unit run away by the disturbance (1e5 A, the current limits off), a law that returns NaN, and one
    whose output takes another shape after 100 samples: both loops stop at the same sample with the same
    message."""
    model = load_model("hand_unit_x", friction=True)
    model.actuator_forcelimited[:] = 0
    model.actuator_ctrllimited[:] = 0
    law = _OwnLaw(0.0)
    calls = []

    def step(x_hu, x_mm, a_hu):
        calls.append(None)
        if np.ndim(current_a):  # an array: handed out from the 101st sample on
            return current_a if len(calls) > 100 else np.zeros((1, 1))
        return np.full((1, 1), current_a)

    law.step = step
    law.reset = lambda batch: calls.clear()
    messages = []
    for compiled in (True, False):
        with pytest.raises(DivergenceError, match=match) as err:
            run(model, np.full((20000, 1), disturbance_a), law, compiled=compiled)
        messages.append((str(err.value), err.value.sample))
    assert messages[0] == messages[1]


def test_a_mujoco_warning_stops_every_loop_at_the_sample_it_appeared():
    """A disturbance growing tenfold every 70 ms, the limits and the runaway bound off: MuJoCo warns (and resets
    its data) at some sample; the compiled loop, a law of your own around it and the all-Python loop all stop
    there, none steps on past it."""
    model = load_model("hand_unit_x", friction=True)
    model.actuator_forcelimited[:] = 0
    model.actuator_ctrllimited[:] = 0
    grow = 10.0 ** (np.arange(12000) / 700.0)[:, None]
    law = _OwnLaw(0.0)
    law.step = lambda x_hu, x_mm, a_hu: np.zeros((1, 1))
    stops = []
    for controller, compiled in ((None, True), (law, True), (None, False), (law, False)):
        with pytest.raises(DivergenceError, match="MuJoCo warning") as err:
            run(model, grow, controller, compiled=compiled, runaway_m=1e30)
        stops.append(err.value.sample)
    assert len(set(stops)) == 1 and 0 < stops[0] < 12000
