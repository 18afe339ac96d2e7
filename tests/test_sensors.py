"""Measurement models: quantization, noise, delay; same seed, same trajectory."""
import mujoco
import numpy as np

from conftest import SCENE_FILES
from controllers.constants import ENCODER_RESOLUTION_M
from twin.sensors import MeasurementModel


def _trajectory(seed):
    m = mujoco.MjModel.from_xml_path(str(SCENE_FILES["foup_xy"]))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    meas = MeasurementModel(m, seed=seed)
    out = np.zeros((2000, m.nsensordata))
    for k in range(2000):
        d.actuator("disturbance_x").ctrl[0] = np.sin(2 * np.pi * 6 * k * m.opt.timestep)
        mujoco.mj_step(m, d)
        meas.measure(d.sensordata, out[k])
    return m, out


def test_same_seed_same_trajectory_and_quantization():
    m, a = _trajectory(3)
    _, b = _trajectory(3)
    _, c = _trajectory(4)
    np.testing.assert_array_equal(a, b)
    assert not np.array_equal(a, c)
    enc = a[:, m.sensor_adr[m.sensor("hand_unit_pos_x").id]]
    counts = enc / ENCODER_RESOLUTION_M
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)
    assert len(np.unique(counts)) > 10  # it moved across many counts


def test_delay_is_whole_samples():
    m = mujoco.MjModel.from_xml_path(str(SCENE_FILES["foup_x"]))
    meas = MeasurementModel(m, seed=0, encoder_resolution_m=0, accel_noise_mps2=0, delay_samples=3)
    readings = [meas.measure(np.full(m.nsensordata, float(k)))[0] for k in range(8)]
    assert readings == [0, 0, 0, 0, 1, 2, 3, 4]
