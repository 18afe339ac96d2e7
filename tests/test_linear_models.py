"""Lumped model of Figure 3-1, thesis TFs, and the twin's linearization against both."""
from dataclasses import replace

import control
import mujoco
import numpy as np
import pytest

from conftest import SCENE_FILES
from controllers.constants import SCENE_TF
from controllers.lumped_model import LumpedParameters, lumped_ss, transfer_function_311
from controllers.thesis_models import THESIS_TFS
from sysid.features import extrema, match_extrema, rms_db_error
from twin import names
from twin.linearize import linearize_frictionless
from twin.parameters import lumped_parameters
from twin.scenes import home_qpos, load_model

P = LumpedParameters(M1=8.5, M2=20.0, k1=3e4, b1=50.0, k2=8e3, b2=30.0, k3=5e3, b3=40.0, M3=4.0, k4=2e3, b4=5.0,
                     m_mm=1.0, k_mm=0.0, b_mm=0.0)


def test_lumped_ss_equals_corrected_eq_311():
    f = np.linspace(0.2, 30, 300)
    ss = lumped_ss(P)[0, 0]
    h_ss = control.frequency_response(ss, 2 * np.pi * f).complex.ravel()
    h_tf = transfer_function_311(P)(2j * np.pi * f)
    np.testing.assert_allclose(h_ss, h_tf, rtol=1e-8)


def test_lumped_dc_gain():
    # static: x1 = F / (k1 + k2 k3 / (k2 + k3)), the FOUP clamp and moving mass carry no static load
    # (a centring spring on the magnet, as in the twin, keeps s = 0 from being a free-mass pole)
    p = replace(P, k_mm=5.0, b_mm=2.0)
    expected = 1.0 / (p.k1 + p.k2 * p.k3 / (p.k2 + p.k3))
    assert control.dcgain(lumped_ss(p)[0, 0]) == pytest.approx(expected, rel=1e-9)


def test_lumped_control_force_is_internal():
    # a free-floating hand unit + moving mass: control force gives zero net momentum -> acc_hu = -(m/M1) acc_mm
    p = LumpedParameters(M1=12.0, M2=20.0, k1=0, b1=0, k2=8e3, b2=0, k3=0, b3=0, m_mm=1.0)
    sys = lumped_ss(p)
    f = np.array([5.0])
    acc_hu = control.frequency_response(sys[2, 1], 2 * np.pi * f).complex.ravel()[0]
    stroke = control.frequency_response(sys[1, 1], 2 * np.pi * f).complex.ravel()[0]
    w = 2 * np.pi * 5.0
    acc_rel = -(w**2) * stroke  # stroke acceleration
    # x_mm'' = x1'' + stroke'';  M1 x1'' + m x_mm'' = 0
    assert p.M1 * acc_hu + p.m_mm * (acc_hu + acc_rel) == pytest.approx(0.0, abs=1e-9)


def test_thesis_312_features_as_printed_in_text():
    # section 3.2.2: peaks 3.2, 5.3, 9 Hz and dips 3.6, 5.7 Hz
    f = np.arange(0.2, 15, 0.01)
    e = extrema(f, THESIS_TFS["3.12"].response(f))
    np.testing.assert_allclose(e["resonances_hz"], [3.2, 5.3, 9.0], rtol=0.02)
    np.testing.assert_allclose(e["antiresonances_hz"], [3.6, 5.7], rtol=0.02)


def _twin_frf(scene, f):
    """Straight from the scene file: home keyframe, mjd_transitionFD, discrete FRF."""
    m = mujoco.MjModel.from_xml_path(str(SCENE_FILES[scene]))
    d = mujoco.MjData(m)
    mujoco.mj_resetDataKeyframe(m, d, m.key("home").id)
    mujoco.mj_forward(m, d)
    nx = 2 * m.nv + m.na
    A, B = np.zeros((nx, nx)), np.zeros((nx, m.nu))
    C, D = np.zeros((m.nsensordata, nx)), np.zeros((m.nsensordata, m.nu))
    mujoco.mjd_transitionFD(m, d, 1e-6, True, A, B, C, D)
    i = m.actuator("disturbance_x").id
    r = m.sensor_adr[m.sensor("hand_unit_pos_x").id]
    z = np.exp(2j * np.pi * f * m.opt.timestep)
    return np.array([C[r] @ np.linalg.solve(zz * np.eye(nx) - A, B[:, i]) + D[r, i] for zz in z]), m


@pytest.mark.parametrize("scene", SCENE_FILES)
def test_calibration_targets(scene):
    """Every visible thesis resonance / anti-resonance within 3 % and RMS log-magnitude <= 1.5 dB (the
    calibration's targets), held at what the shipped scenes reach: measured 0.05 / 0.12 / 0.72 dB RMS and worst
    feature errors 0.10 / 1.76 / 0.90 % (hand_unit_x / foup_x / foup_xy), limits about twice that."""
    tf = THESIS_TFS[SCENE_TF[scene]]
    f = np.arange(tf.band_hz[0], tf.band_hz[1] + 1e-9, 0.01)
    h, _ = _twin_frf(scene, f)
    ref = tf.response(f)
    assert rms_db_error(h, ref) <= {"hand_unit_x": 0.1, "foup_x": 0.25, "foup_xy": 1.45}[scene]
    e_ref, e_twin = extrema(f, ref), extrema(f, h)
    worst = {"hand_unit_x": 0.003, "foup_x": 0.03, "foup_xy": 0.02}[scene]
    for key in ("resonances_hz", "antiresonances_hz"):
        errors = match_extrema(e_twin[key], e_ref[key])
        assert max(errors, default=0.0) <= worst, (key, e_ref[key], e_twin[key])


@pytest.mark.parametrize("scene", SCENE_FILES)
def test_twin_linearization_matches_lumped_model(scene):
    tf = THESIS_TFS[SCENE_TF[scene]]
    f = np.arange(tf.band_hz[0], tf.band_hz[1] + 1e-9, 0.02)
    h, m = _twin_frf(scene, f)
    lumped = lumped_ss(lumped_parameters(m, "x", home_qpos(m)))[0, 0]
    h_l = m.actuator("disturbance_x").gear[0] * control.frequency_response(lumped, 2 * np.pi * f).complex.ravel()
    # same units (m/A), no normalization. What the lumped model leaves out (hand-unit tilt and twist on the
    # cables, the stinger line above the centre of mass, the stingers' own modes) shifts the sharp pairs a
    # little: measured 0.25 / 0.46 / 0.69 dB RMS, worst 0.39 / 0.93 / 2.0 dB right beside a resonance (held at
    # about twice that, foup_xy's worst at 1.25 x)
    err_db = 20 * np.log10(np.abs(h / h_l))
    assert np.sqrt(np.mean(err_db**2)) < {"hand_unit_x": 0.5, "foup_x": 0.9, "foup_xy": 1.4}[scene]
    assert np.max(np.abs(err_db)) < {"hand_unit_x": 0.8, "foup_x": 1.9, "foup_xy": 2.5}[scene]


def test_the_response_matrix_is_each_pairs_frequency_response():
    """One diagonalization for every actuator/component pair gives what :meth:`frequency_response` gives pair
    by pair (the ILC's model of foup_xy: hand-unit acceleration X/Y per disturbance current X/Y); measured
    1.7e-14 of the largest response apart."""
    lin = linearize_frictionless(load_model("foup_xy"))
    f = np.linspace(0.0, 400.0, 2001)
    acts = [names.disturbance(a) for a in "xy"]
    h = lin.response_matrix(acts, names.HAND_UNIT_ACC, [names.component(a) for a in "xy"], f)
    assert h.shape == (len(f), 2, 2)
    for i, a_out in enumerate("xy"):
        for j, act in enumerate(acts):
            pair = lin.frequency_response(act, names.HAND_UNIT_ACC, f, names.component(a_out))
            assert np.max(np.abs(h[:, i, j] - pair)) <= 1e-12 * np.max(np.abs(pair))
    with pytest.raises(KeyError, match="no actuator"):
        lin.response_matrix(["disturbance_z"], names.HAND_UNIT_ACC, [0], f)
