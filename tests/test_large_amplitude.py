"""The twin at large amplitude, where the lumped model stops describing it: what the twin does that a linear
model cannot, each effect measured and isolated (twin/compare.py)."""
import mujoco
import numpy as np
import pytest

from sysid.validation import excitation_profile
from twin import compare, names
from twin.physics import Physics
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


def test_profiles_stepped_side_by_side_read_what_each_alone_and_a_python_loop_read():
    """Rows of forces run as copies on one batch, in stretches (the last shorter): each row's hand unit and yaw are
    those of the row run alone, bit for bit, and the hand unit that of one copy stepped from Python with
    ``mujoco.mj_step``; the yaw is that copy's rotation about the vertical from home, within 1e-15 rad (numpy's
    quaternion product against MuJoCo's)."""
    model = load_model("foup_x")
    n = compare._STRETCH + 700
    force = np.outer([20.0, 200.0], excitation_profile(n * model.opt.timestep, float(model.opt.timestep), 1.0, 3))
    x, yaw = compare.simulate_twin_yaw(model, force)
    assert np.max(np.abs(yaw[1])) > 1e-4  # the larger force does yaw the hand unit (measured 0.5 mrad)
    physics = Physics.from_model(model)
    hand_unit, act = model.body(names.HAND_UNIT).id, model.actuator(names.disturbance("x")).id
    row = names.sensor_row(model, names.hand_unit_pos("x"))
    for r, f in enumerate(force):
        alone = compare.simulate_twin_yaw(model, f)
        np.testing.assert_array_equal(alone[0], x[r])
        np.testing.assert_array_equal(alone[1], yaw[r])
        physics.reset_to_home()
        data = physics.data.ptr
        rest, home_inv, rel = data.sensordata[row], np.empty(4), np.empty(4)
        mujoco.mju_negQuat(home_inv, data.xquat[hand_unit])
        ref_x, ref_yaw = np.empty(n), np.empty(n)
        for k, c in enumerate(f / physics.force_constants("x").disturbance):
            data.ctrl[act] = c
            mujoco.mj_step(model, data)
            ref_x[k] = data.sensordata[row] - rest
            mujoco.mju_mulQuat(rel, home_inv, data.xquat[hand_unit])
            ref_yaw[k] = np.arctan2(2 * (rel[0] * rel[3] + rel[1] * rel[2]), 1 - 2 * (rel[2] ** 2 + rel[3] ** 2))
        np.testing.assert_array_equal(x[r], ref_x)
        np.testing.assert_allclose(yaw[r], ref_yaw, rtol=0, atol=1e-15)
