"""The open loop's floor: how far its peaks move under 1 mA nudges on the control VCAs."""

import numpy as np
import pytest

from twin.closed_loop import run
from twin.errors import InputError
from twin.metrics import peaks
from twin.open_loop_floor import OpenLoopFloor
from twin.scenes import load_model
from twin.studies import robustness_families as rf


def test_an_unnudged_copy_is_the_open_loop_bit_for_bit():
    """With no nudge the batched copies are ``closed_loop.run``'s open loop: same start, same readings at rest."""
    model = load_model("foup_xy", friction=True)
    cur = rf.impact_currents(3, float(model.opt.timestep), "xy", 1.0)
    floor = OpenLoopFloor(model, "xy", nudges=2, rms_a=0.0)
    got = floor.nudged_peaks(cur)
    want = peaks(run(model, cur, None, axes="xy"))
    for row in got:
        assert row.tolist() == [want[s] for s in floor.signals]
    assert set(floor.floor(want, cur)["floor"].values()) == {0.0}


def test_one_copy_on_a_scene_without_a_foup_is_the_open_loop_bit_for_bit():
    """hand_unit_x has no FOUP: only the hand unit is nudged, read off its joint with MuJoCo's sensors off, on
    one MjData instead of a batch; still the open loop's peak exactly, and a nudge raises or lowers it."""
    model = load_model("hand_unit_x", friction=True)
    cur = rf.impact_currents(1, float(model.opt.timestep), "x", 1.0)
    want = peaks(run(model, cur, None, axes="x"))
    still = OpenLoopFloor(model, "x", nudges=1, rms_a=0.0)
    assert still.signals == ["hand_unit_x"]
    assert still.nudged_peaks(cur).tolist() == [[want["hand_unit_x"]]]
    got = OpenLoopFloor(model, "x", nudges=1).floor(want, cur)
    assert 0 < got["floor"]["hand_unit_x"] < 1e-3 and got["floor_up"]["hand_unit_x"] in (0.0, got["floor"]["hand_unit_x"])


def test_a_quiet_input_has_a_floor_far_below_a_percent():
    """On played impacts (seed 0, its first 1.5 s on foup_xy) two 1 mA nudges move no peak by more than 5e-4
    (measured <= 1.64e-4, FOUP Y)."""
    model = load_model("foup_xy", friction=True)
    cur = rf.impact_currents(0, float(model.opt.timestep), "xy", 1.5)
    floor = OpenLoopFloor(model, "xy", nudges=2)
    got = floor.floor(peaks(run(model, cur, None, axes="xy")), cur)
    assert max(got["floor"].values()) < 5e-4, got


def test_slow_forcing_makes_the_foup_peak_chaotic_and_not_the_hand_units():
    """Under the full-current 1 Hz sine the FOUP knocks on its clamp's ends: a 1 mA nudge, far too small to move
    anything else, moves its peak by tens of percent (measured 0.82 with these two nudges: 28 -> 51 m/s^2), while
    the hand unit's peak moves by under 1.3 % (measured 0.0065) on foup_x."""
    model = load_model("foup_x", friction=True)
    cur = rf.slow_forcing(model, "x", 3.0)["sine_1hz"]
    floor = OpenLoopFloor(model, "x", nudges=2)
    got = floor.floor(peaks(run(model, cur, None, axes="x")), cur)["floor"]
    assert got["foup_acc_x"] > 0.4 and got["hand_unit_x"] < 0.013, got


def test_bad_floor_settings_are_refused():
    model = load_model("foup_x")
    for kwargs, needle in (({"nudges": 0}, "nudges"), ({"nudges": 1.5}, "nudges"), ({"rms_a": -1e-3}, "RMS"),
                           ({"rms_a": np.nan}, "RMS")):
        with pytest.raises(InputError, match=needle):
            OpenLoopFloor(model, "x", **kwargs)
    with pytest.raises(InputError, match="disturbance current"):
        OpenLoopFloor(model, "x", nudges=1).nudged_peaks(np.zeros((10, 2)))
