"""The closed loop's linear frequency response on the twin: the time-domain loop, Bode's integral, stability."""

from dataclasses import replace

import numpy as np
import pytest

from twin.closed_loop import run
from twin.design.tuning import SHIPPED, TWIN_TUNING, twin_dobc
from twin.loop_response import LoopModel, controller_state_space, extremes
from twin.scenes import load_model
from twin.sensors import MeasurementModel

BUILDERS = SHIPPED


@pytest.fixture(scope="module")
def foup_xy():
    model = load_model("foup_xy", friction=False)
    return model, LoopModel(model, "xy")


def _lock_in_ratios(model, name, f_hz, drive, delay=1):
    """Closed/open first-harmonic ratio per axis of the hand unit and the FOUP on the twin, frictionless, 0.05 A
    sines with the phasors ``drive`` on the actuation VCAs for 1.5 s, locked in over the last 4 periods, no
    encoder counts or accelerometer noise."""
    dt = float(model.opt.timestep)
    n = int(round(1.5 / dt))
    t = np.arange(n) * dt
    cur = np.column_stack([0.05 * np.abs(p) * np.sin(2 * np.pi * f_hz * t + np.angle(p)) for p in drive])
    tail = slice(n - int(round(4 / f_hz / dt)), n)
    lock = np.exp(-2j * np.pi * f_hz * t[tail])
    quiet = MeasurementModel(model, encoder_resolution_m=0.0, accel_noise_mps2=0.0, delay_samples=delay)
    ol = run(model, cur, None, axes="xy", friction=False, measurement=quiet)
    cl = run(model, cur, BUILDERS[name](model, "xy"), axes="xy", friction=False, measurement=quiet)
    return {sig: np.abs(lock @ getattr(cl, sig)[tail]) / np.abs(lock @ getattr(ol, sig)[tail])
            for sig in ("hand_unit", "foup_acc")}


@pytest.mark.parametrize("name,f_hz,drive,delay", [
    ("dobc", 8.0, (1, 0), 1), ("dobc", 27.2, (1, 0), 1), ("dobc", 8.0, (1, 0), 2), ("dobc", 27.2, (1, -1j), 1),
    ("pid", 31.0, (1, -1j), 1),
    pytest.param("lqg", 8.0, (1, 0), 1, marks=pytest.mark.slow),
    pytest.param("lqg", 27.2, (1, 0), 1, marks=pytest.mark.slow)])
def test_the_linear_loop_is_the_twins_loop_on_a_small_sine(foup_xy, name, f_hz, drive, delay):
    """The twin's own closed loop (compiled DOBC / PID, the LQG from Python), X alone or both axes as the scan
    drives them, with the testbed's one-sample delay or two: the first-harmonic closed/open ratios of the hand
    unit and the FOUP are the linear loop's within 0.8 % (measured: at most 0.35 %, the transient's remainder;
    after 0.44 s it was still 2.2 % off at 27.2 Hz, next to the FOUP's notch; the governor and the authority
    gain stay idle at 0.05 A)."""
    model, _ = foup_xy
    lm = LoopModel(model, "xy", delay_samples=delay)
    measured = _lock_in_ratios(model, name, f_hz, drive, delay)
    lin = lm.response(BUILDERS[name](model, "xy"), [f_hz], drive=None if drive[1] == 0 else drive)
    axes = [0] if drive[1] == 0 else [0, 1]
    for sig, got in measured.items():
        np.testing.assert_allclose(got[axes], lin.ratio(sig)[0, axes], rtol=0.008, err_msg=sig)


@pytest.mark.parametrize("name", list(BUILDERS))
def test_bodes_integral_is_the_open_loops_unstable_poles(foup_xy, name):
    """(1/pi) int_0^pi ln|det S| = sum of ln|p| over the open loop's poles outside the unit circle, for the
    strictly proper loop (the one-sample read delay) closed stably. Measured on 8000 frequencies: |error| <=
    9.3e-7 for the stable PID, DOBC and shaped DOBC (sum 0), and 2.2e-7 against the LQG's 0.0895 (its
    controller has an unstable pole): the reduction in one band is paid for in another, exactly."""
    model, lm = foup_xy
    ctl = BUILDERS[name](model, "xy")
    poles = lm.closed_loop_poles(ctl)
    assert np.max(np.abs(poles)) < 1.0 + 1e-9  # closed loop stable (integrators with zero gain sit at 1)
    want = lm.open_loop_unstable_log_sum(ctl)
    assert lm.bode_integral(ctl) == pytest.approx(want, abs=2e-6)
    if name == "lqg":
        assert want > 0.05  # measured 0.0895: the identity is checked off zero too


def test_the_foups_bulge_sits_on_the_actuation_paths_transmission_zero(foup_xy):
    """The stinger -> FOUP path has a zero near 29.4 Hz (X) that the control VCA's path lacks: there every
    controller that acts fills the notch, and the closed/open ratio is largest (measured: PID 2.8x, DOBC 14x
    at 29.4 Hz), while the hand unit, which the loops measure, stays within 1.8x (measured 1.15-1.73x)."""
    model, lm = foup_xy
    f = np.linspace(20.0, 45.0, 251)
    depth = [abs(lm.plant(x)[lm.signals["foup_acc"][0], lm.disturbances[0]]) for x in f]
    f_zero = f[int(np.argmin(depth))]
    assert 28.5 < f_zero < 30.5
    assert min(depth) < 0.05 * abs(lm.plant(5.0)[lm.signals["foup_acc"][0], lm.disturbances[0]])
    for name in ("pid", "dobc"):
        r = lm.response(BUILDERS[name](model, "xy"), f)
        foup, hu = r.ratio("foup_acc")[:, 0], r.ratio("hand_unit")
        assert abs(f[int(np.argmax(foup))] - f_zero) < 0.3
        assert foup.max() > 2.0 and hu.max() < 1.8


def test_a_controller_without_a_linear_law_and_bad_requests_are_refused(foup_xy):
    model, lm = foup_xy
    with pytest.raises(TypeError, match="no linear law"):
        controller_state_space(object(), 2)
    with pytest.raises(ValueError, match="drive"):
        lm.response(BUILDERS["pid"](model, "xy"), [5.0], drive=[0, 0])
    with pytest.raises(ValueError, match="frequencies"):
        lm.response(BUILDERS["pid"](model, "xy"), [6000.0])
    with pytest.raises(ValueError, match="delay"):
        LoopModel(model, "xy", delay_samples=0)


def test_the_centred_magnets_leave_the_hand_units_yaw_undamped(foup_xy):
    """The least damped mode of foup_xy is the hand unit's yaw on its cables (0.75 Hz, zeta 1.5 %): in the open
    loop the magnets rest on their soft suspension (0.36 Hz), the yaw moves the hand unit under them, and their
    slide dampers take its energy. Centred by a loop at 2-4 Hz the magnets move with the hand unit, and the
    yaw keeps almost none (measured: zeta 0.026 % with the PID, 0.003 % with the DOBC, 0.17 % with the shaped
    DOBC's 2 Hz centring): no shipped loop damps the yaw as the resting magnets do."""
    model, lm = foup_xy
    plant = lm.least_damped_mode()
    assert plant["f_hz"] == pytest.approx(0.753, abs=0.01) and plant["zeta"] == pytest.approx(0.0148, rel=0.05)
    for name in ("pid", "dobc", "shaped_dobc"):
        mode = lm.least_damped_mode(BUILDERS[name](model, "xy"))
        assert abs(mode["f_hz"] - plant["f_hz"]) < 0.05 and mode["zeta"] < 0.2 * plant["zeta"], name
    # the yaw's damping is the magnets' dampers': without them it has none (measured zeta 4.7e-7)
    undamped = load_model("foup_xy", friction=False)
    for joint in ("moving_mass_x", "moving_mass_y"):
        undamped.dof_damping[undamped.jnt_dofadr[undamped.joint(joint).id]] = 0.0
    assert LoopModel(undamped, "xy").least_damped_mode()["zeta"] < 1e-5


def test_a_slower_observer_keeps_the_dobcs_hand_unit_bulge_under_1_3x_on_foup_xy(foup_xy):
    """Driven as the scan drives (Y a quarter period behind X): the shipped DOBC (Q 300 rad/s, observer gain 0.6)
    bulges the hand unit 1.42x; Q 200 rad/s with gain 0.5 keeps it at 1.28x (measured) and stays stable, its
    yaw damped by zeta 6.8e-6 against the shipped 2.6e-5 (measured); gain 0.4 at the same corner turns the
    yaw unstable (zeta -2.4e-6, measured): the yaw is what such tuning runs into."""
    model, lm = foup_xy
    f = np.geomspace(0.5, 50.0, 300)
    drive = [1.0, -1j]
    shipped = lm.response(twin_dobc(model, "xy"), f, drive=drive).worst_axis("hand_unit").max()
    slower = twin_dobc(model, "xy", tuning=replace(TWIN_TUNING, q_rad_s=200.0, observer_gain=0.5))
    slow_bulge = lm.response(slower, f, drive=drive).worst_axis("hand_unit").max()
    assert shipped > 1.35 and slow_bulge < 1.3
    assert 0 < lm.least_damped_mode(slower)["zeta"] < lm.least_damped_mode(twin_dobc(model, "xy"))["zeta"]
    weaker = twin_dobc(model, "xy", tuning=replace(TWIN_TUNING, q_rad_s=200.0, observer_gain=0.4))
    assert lm.least_damped_mode(weaker)["zeta"] < 0 and np.max(np.abs(lm.closed_loop_poles(weaker))) > 1.0


def test_extremes_names_the_largest_ratio_on_each_side_of_the_deepest_cut():
    """A cut at 10 Hz between a 1.2x hump at 3 Hz and a 1.5x one at 30 Hz: each side's largest is its hump; a
    cut at the grid's first frequency leaves nothing below it (None)."""
    f = np.array([1.0, 3.0, 5.0, 10.0, 20.0, 30.0, 50.0])
    e = extremes(f, np.array([1.0, 1.2, 0.8, 0.1, 0.9, 1.5, 1.1]))
    assert (e["max_ratio"], e["at_hz"], e["min_ratio"], e["min_at_hz"]) == (1.5, 30.0, 0.1, 10.0)
    assert (e["below_cut_max_ratio"], e["below_cut_at_hz"]) == (1.2, 3.0)
    assert (e["above_cut_max_ratio"], e["above_cut_at_hz"]) == (1.5, 30.0)
    first = extremes(f, np.array([0.1, 1.2, 0.8, 0.5, 0.9, 1.5, 1.1]))
    assert first["below_cut_max_ratio"] is None and first["below_cut_at_hz"] is None
    assert first["above_cut_max_ratio"] == 1.5
