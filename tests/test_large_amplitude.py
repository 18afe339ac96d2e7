"""The twin at large amplitude, where the lumped model stops describing it: what the twin does that a linear
model cannot, each effect measured and isolated (twin/compare.py)."""
import numpy as np
import pytest

from sysid.validation import excitation_profile
from twin import compare, names
from twin.scenes import load_model


def _six_mm_force(scene: str, duration_s: float = 6.0, seed: int = 0):
    """The compare job's large-amplitude force [N]: the excitation profile scaled so the lumped model's
    hand unit peaks at 6 mm, and the lumped response [m]."""
    model = load_model(scene)
    unit = excitation_profile(duration_s, float(model.opt.timestep), 1.0, seed)
    lumped = compare.simulate_lumped(model, unit)
    scale = 6e-3 / np.max(np.abs(lumped))
    return unit * scale, lumped * scale


def _offset_m(twin, lumped) -> float:
    tail = slice(-len(twin) // 3, None)
    return float(np.mean(twin[tail]) - np.mean(lumped[tail]))


@pytest.mark.slow
def test_foup_x_large_amplitude_offset_is_the_hand_units_yaw():
    """On ``foup_x`` at 6 mm the hand unit's ~1.2 Hz yaw mode is pumped by the stinger's push (it acts 0.25 m
    off the yaw axis) and the coil encoder reads the yaw as a one-sided offset. Measured (seed 0): yaw peak
    180 mrad at 1.17 Hz, offset +2.79 mm over the last third. With the yaw damped out (a 1e4 N m s/rad
    damper on the hand unit's yaw, nothing else changed; the joint limits left as they are) the offset goes
    (measured +0.025 mm, yaw 0.06 mrad): the yaw is its cause."""
    force, lumped = _six_mm_force("foup_x")
    model = load_model("foup_x")
    twin, yaw = compare.simulate_twin_yaw(model, force)
    assert np.max(np.abs(yaw)) > 0.09
    assert compare.dominant_hz(yaw, float(model.opt.timestep)) == pytest.approx(1.17, abs=0.25)
    assert _offset_m(twin, lumped) > 1.4e-3
    held = load_model("foup_x")
    dof = held.jnt_dofadr[held.joint(names.HAND_UNIT).id] + 5  # the free joint's rotation about z
    held.dof_damping[dof] += 1e4
    twin_held, yaw_held = compare.simulate_twin_yaw(held, force)
    assert np.max(np.abs(yaw_held)) < 0.01
    assert abs(_offset_m(twin_held, lumped)) < 0.2e-3


def test_yaw_is_measured_from_home_and_caption_names_it():
    """At rest the read-outs stay at zero: over 20 ms within 1e-8 m and 1e-8 rad of home (measured 1.7e-9 m and
    3.9e-9 rad, the home keyframe's equilibrium residual); the caption explains a yaw only where one is large."""
    model = load_model("hand_unit_x")
    x, yaw = compare.simulate_twin_yaw(model, np.zeros(200))
    assert np.max(np.abs(yaw)) < 1e-8 and np.max(np.abs(x)) < 1e-8
    quiet = {"cases": {"small_amplitude": {"nrmse": 0.03, "yaw_peak_rad": 1e-4, "yaw_hz": 1.0, "twin_offset_m": 0}}}
    assert "below 10 mrad" in compare.time_caption(quiet)
    loud = {"cases": {"large_amplitude": {"nrmse": 1.4, "yaw_peak_rad": 0.18, "yaw_hz": 1.17,
                                          "twin_offset_m": 2.8e-3}}}
    assert "yaws up to 180 mrad" in compare.time_caption(loud) and "+2.8 mm" in compare.time_caption(loud)
    assert compare.time_caption({"cases": {}}).startswith("x_HU is")
