"""Double PI and DOBC building blocks: filter state updates, signs, saturation, closed loop on the lumped model."""
import control
import numpy as np
import pytest
from scipy import signal

from controllers.discrete import SOSBank
from controllers.dobc import DOBC, THESIS_GAINS, DoublePI, PIGains, linear_system, state_space
from controllers.lumped_model import lumped_ss, transfer_function_311
from controllers.observer import discretize, observer_tf
from controllers.shaped_dobc import CancellationFilter, ShapedDOBC
from controllers.stability import closed_loop
from sysid.linear_plant import LinearPlant
from sysid.plant import run_open_loop
from twin.closed_loop import run
from twin.design.tuning import TwinTuning, thesis_dobc, twin_dobc, twin_pid
from twin.errors import DivergenceError
from twin.parameters import lumped_parameters
from twin.plant import TwinPlant
from twin.scenes import home_qpos, load_model

DT = 1e-4


def test_thesis_gains_are_converted_from_um_once():
    assert THESIS_GAINS.kp_hu == pytest.approx(6000.0) and THESIS_GAINS.ki_hu == pytest.approx(25000.0)
    assert THESIS_GAINS.kp_mm == pytest.approx(200.0) and THESIS_GAINS.ki_mm == 0.0


def test_sos_bank_equals_scipy_sosfilt_over_a_batch():
    sos = discretize(observer_tf(control.tf([1.0], [1.0, 3.0, 900.0]), 150.0), DT, "zoh").sos
    x = np.random.default_rng(1).standard_normal((3, 2, 500))  # batch, channels, time
    bank = SOSBank(sos)
    bank.reset(3, 2)
    y = np.stack([bank.step(x[:, :, k]).copy() for k in range(500)], axis=-1)
    np.testing.assert_allclose(y, signal.sosfilt(sos, x, axis=-1), rtol=1e-10, atol=1e-12)


def _lumped():
    model = load_model("hand_unit_x")
    p = lumped_parameters(model, "x", home_qpos(model))
    return p, lumped_ss(p)


def test_only_the_physical_signs_close_a_stable_double_pi_loop():
    """Thesis gains on the lumped hand-unit model: the reaction pushes the hand unit (current -> -6.8 N on
    it), the coil pushes the magnet; every other sign choice is unstable. One pole stays at 0: the
    hand-unit integrator against an internal force has no DC authority (K_I,MM = 0 leaves the magnet's
    mean position free) -- the drift the moving-mass stroke has to absorb."""
    _, sys = _lumped()
    A, B, C = sys.A, sys.B[:, [1]] * 6.8, sys.C[[0, 1], :]
    g = THESIS_GAINS

    def max_re(sh, sm):
        K = np.array([[sh * g.kp_hu, sm * g.kp_mm]])
        Acl = np.block([[A + B @ K @ C, B * sh * g.ki_hu], [C[[0], :], np.zeros((1, 1))]])
        return np.linalg.eigvals(Acl).real.max()

    # DoublePI's own convention: i = hu_sign * PI(e_hu) + PI(e_mm) with e = -x and hu_sign = -1
    assert max_re(+1, -1) < 1e-6
    for sh, sm in ((-1, -1), (1, 1), (-1, 1)):
        assert max_re(sh, sm) > 1.0


def _closed_loop(controller, force):
    _, sys = _lumped()
    plant = LinearPlant(sys, DT, ["F_dist", "F_ctrl"], ["x_hu", "stroke", "acc_hu"])
    x, mm, u = np.zeros((1, 1)), np.zeros((1, 1)), np.zeros((1, 1, 2))
    out = np.zeros((len(force), 3))
    if controller is not None:
        controller.reset(1)
    for k, f in enumerate(force):
        i = controller.step(x, mm) if controller is not None else np.zeros((1, 1))
        u[0, 0] = f, 6.8 * i[0, 0]
        y = plant.advance(u)[0, 0]
        x[0, 0], mm[0, 0] = y[0], y[1]
        out[k] = y[0], y[1], i[0, 0]
    return out


@pytest.mark.slow
def test_at_8_hz_the_double_pi_and_the_twin_dobc_cut_the_hand_unit_without_saturating():
    """Figure 4-3(c): at 8 Hz (above the 5.9 Hz magnet suspension the moving-mass PI makes) the inertial
    actuator has authority. On the lumped hand_unit_x, steady state, hand-unit amplitude closed / open measured:
    the thesis' double PI 0.23, the twin DOBC 0.66, neither saturating; the thesis-recipe DOBC reads 0.33 only
    while saturated on 74 % of the samples (its limit cycle, the closed-loop pole test below)."""
    p, _ = _lumped()
    t = np.arange(15000) * DT
    force = 5.0 * np.sin(2 * np.pi * 8.0 * t)
    open_peak = np.abs(_closed_loop(None, force)[7500:, 0]).max()
    limit = 33.0 / 6.8
    model = load_model("hand_unit_x", friction=True)
    for ctl, measured in ((DoublePI(DT), 0.23), (twin_dobc(model, "x"), 0.66)):
        y = _closed_loop(ctl, force)
        assert np.abs(y[7500:, 0]).max() / open_peak < measured + 0.05
        assert np.abs(y[:, 2]).max() < limit
    do = discretize(observer_tf(transfer_function_311(p), 150.0), DT, "tustin")
    y = _closed_loop(DOBC(DT, do.sos), force)
    assert np.mean(np.abs(y[:, 2]) >= limit - 1e-9) > 0.6


def test_saturation_freezes_the_integrators():
    ctl = DoublePI(DT, current_limit_a=0.1)
    ctl.reset(1)
    big = np.full((1, 1), 1e-2)  # 10 mm: far past the limit
    for _ in range(100):
        i = ctl.step(big, np.zeros((1, 1)))
    assert abs(i[0, 0]) == pytest.approx(0.1)
    frozen = ctl.int_hu.copy()
    ctl.step(big, np.zeros((1, 1)))
    np.testing.assert_array_equal(ctl.int_hu, frozen)


def test_closed_loop_runner_open_loop_matches_the_plant_and_counts_end_stop_hits():
    t = np.arange(6000) * DT
    dist = (0.5 * np.sin(2 * np.pi * 4.0 * t))[:, None]
    r = run("hand_unit_x", dist, None, friction=False)
    plant = TwinPlant("hand_unit_x", inputs=["disturbance_x"], outputs=["hand_unit_pos_x"])
    y = run_open_loop(plant, dist, ["disturbance_x"], ["hand_unit_pos_x"])[:, 0]
    np.testing.assert_allclose(r.hand_unit[:, 0], y - y[0], atol=1e-12)
    assert r.end_stop_hits == 0 and r.saturation_fraction == 0.0

    class Bang:  # a controller that slams the magnet from stop to stop at 5 Hz
        limit = 4.85

        def reset(self, batch):
            self.k = 0

        def step(self, x_hu, x_mm):
            self.k += 1
            return np.full((1, 1), 4.85 if (self.k // 1000) % 2 == 0 else -4.85)

    r = run("hand_unit_x", np.zeros((6000, 1)), Bang(), friction=False)
    assert r.end_stop_hits >= 4 and r.saturation_fraction == 1.0


def test_a_runaway_stops_with_the_time_and_signal():
    """The control VCA's force is internal (it cannot fling the hand unit away: a magnet driven into its
    stop with 1e7 A just rests there), so a runaway is forced from outside: a disturbance far beyond the
    actuation VCA's 10 A, which MuJoCo would clamp, applied past the clamp through ctrlrange."""
    model = load_model("hand_unit_x", friction=False)
    model.actuator_ctrllimited[:] = 0
    model.actuator_forcelimited[:] = 0
    with pytest.raises(DivergenceError, match=r"diverged at t = [0-9.]+ s: hand_unit_pos_x"):
        run(model, np.full((20000, 1), 1e5), DoublePI(DT))


@pytest.mark.parametrize("kind", ["open", "pid", "dobc", "dobc_q", "dobc_damped"])
def test_compiled_kernels_equal_the_numpy_controllers_sample_for_sample(kind):
    """twin.kernels runs the same law as controllers.dobc: identical logs, bit for bit."""
    model = load_model("foup_xy", friction=True)
    p = lumped_parameters(model, "x", home_qpos(model))
    s = control.tf("s")
    do = discretize(observer_tf(transfer_function_311(p), 80.0), DT, "tustin")
    q = discretize((80.0 / (s + 80.0)) ** 2, DT, "tustin")
    make = {"open": lambda: None, "pid": lambda: DoublePI(DT, 2), "dobc": lambda: DOBC(DT, do.sos, 2),
            "dobc_q": lambda: DOBC(DT, do.sos, 2, q_sos=q.sos),
            "dobc_damped": lambda: DOBC(DT, do.sos, 2, PIGains(600.0, 0.0, 20.0, 0.0, 2.0), q_sos=q.sos)}[kind]
    t = np.arange(4000) * DT
    dist = np.column_stack([0.5 * np.sin(2 * np.pi * 6 * t), 0.4 * np.sin(2 * np.pi * 9 * t)])
    a = run(model, dist, make(), axes="xy", compiled=True)
    b = run(model, dist, make(), axes="xy", compiled=False)
    for field in ("hand_unit", "moving_mass", "control_current", "foup_acc"):
        np.testing.assert_array_equal(getattr(a, field), getattr(b, field))
    assert a.end_stop_hits == b.end_stop_hits and a.saturation_fraction == b.saturation_fraction


def test_compiled_shaped_dobc_equals_the_numpy_one():
    """The shaped DOBC's kernel (twin.kernels, kind 3) runs the numpy law: same logs and the same recorded
    disturbance estimate. Encoders unquantized: the filter's sums run in another order in numpy (einsum),
    and a 1e-16 difference could flip an encoder count and then grow."""
    model = load_model("foup_xy", friction=True)
    p = lumped_parameters(model, "x", home_qpos(model))
    s = control.tf("s")
    do = discretize(observer_tf(transfer_function_311(p), 300.0), DT, "tustin")
    q = discretize((300.0 / (s + 300.0)) ** 2, DT, "tustin")
    theta = np.random.default_rng(2).normal(scale=0.05, size=(2, 1 + 5 + 3))
    theta[:, 0] = 0.5  # a stable loop (a random filter can be unstable, and an unstable loop grows any 1e-16)
    f = CancellationFilter(theta, (8.0, 25.0), (5, 3), DT)
    t = np.arange(4000) * DT
    # small enough for no end-stop contact and no saturation (both nonsmooth: they grow any 1e-16)
    dist = np.column_stack([0.15 * np.sin(2 * np.pi * 6 * t), 0.12 * np.sin(2 * np.pi * 9 * t)])
    runs, logs = [], []
    for compiled in (True, False):
        ctl = ShapedDOBC(DT, do.sos, f, 2, gains=PIGains(0.0, 0.0, 20.0, 0.0, 2.0), q_sos=q.sos)
        ctl.record(len(dist))
        runs.append(run(model, dist, ctl, axes="xy", compiled=compiled, quantize=False))
        logs.append(ctl.disturbance_log)
    a, b = runs
    for field in ("hand_unit", "moving_mass", "control_current", "foup_acc"):
        sig = getattr(b, field)
        np.testing.assert_allclose(getattr(a, field), sig, rtol=0, atol=1e-9 * np.abs(sig).max())
    np.testing.assert_allclose(logs[0], logs[1], rtol=0, atol=1e-9 * np.abs(logs[1]).max())
    assert b.end_stop_hits == 0 and b.saturation_fraction == 0 and np.abs(b.control_current).max() > 0.05


def test_twin_centring_is_a_damped_magnet_suspension():
    """kp_mm * 6.8 N/A = m w^2 and kd_mm * 6.8 = 2 zeta w m: the magnet's centring poles sit at 4 Hz, zeta 0.7."""
    kp, kd = TwinTuning(centring_hz=4.0, centring_zeta=0.7).centring()
    poles = np.roots([1.0, kd * 6.8, kp * 6.8])  # 1 kg magnet
    assert np.abs(poles[0]) == pytest.approx(2 * np.pi * 4.0) and -poles[0].real / np.abs(poles[0]) == pytest.approx(0.7)
    with pytest.raises(ValueError, match="kd_mm"):
        PIGains(1.0, 0.0, 1.0, 0.0, -1.0)



def test_state_space_of_the_law_reproduces_its_steps():
    p = lumped_parameters(load_model("foup_x"), "x", home_qpos(load_model("foup_x")))
    s = control.tf("s")
    do = discretize(observer_tf(transfer_function_311(p), 300.0), DT, "tustin")
    q = discretize((300.0 / (s + 300.0)) ** 2, DT, "tustin")
    ctl = DOBC(DT, do.sos, 1, PIGains(600.0, 50.0, 90.0, 1.0, 5.0), q_sos=q.sos)
    A, B, C, D = state_space(ctl)
    u = np.random.default_rng(0).normal(scale=1e-4, size=(300, 2))
    ctl.reset(1)
    x = np.zeros(len(A))
    for k in range(300):
        want = ctl.linear_step(u[k:k + 1, :1], u[k:k + 1, 1:])[0, 0]
        got = (C @ x + D @ u[k])[0]
        x = A @ x + B @ u[k]
        assert got == pytest.approx(want, rel=1e-9, abs=1e-12)


def test_the_linear_parts_are_python_control_systems_continuous_and_discrete():
    """The DOBC's linear law as a discrete ``control.StateSpace`` has :func:`state_space`'s matrices and its
    sample period; the lumped model sampled with a zero-order hold keeps its DC gains (a c2d identity: the
    ZOH of a stable system maps s = 0 to z = 1 with the same gain) and its poles map to exp(p dt)."""
    model = load_model("foup_x")
    p = lumped_parameters(model, "x", home_qpos(model))
    ctl = twin_dobc(load_model("foup_x", friction=True), "x")
    sys_d = linear_system(ctl)
    A, B, C, D = state_space(ctl)
    assert isinstance(sys_d, control.StateSpace) and sys_d.dt == ctl.dt
    assert np.array_equal(sys_d.A, A) and np.array_equal(sys_d.D, D)
    assert sys_d.input_labels == ["x_hu", "x_mm"] and sys_d.output_labels == ["i"]
    cont, disc = lumped_ss(p), lumped_ss(p, dt=DT)
    assert control.isctime(cont) and disc.dt == DT and disc.output_labels == cont.output_labels
    x_over_f = lambda s: s[0, 0]  # noqa: E731  x_hu per F_dist [m/N]
    assert control.dcgain(x_over_f(disc)) == pytest.approx(control.dcgain(x_over_f(cont)), rel=1e-9)
    want = np.sort_complex(np.exp(cont.poles() * DT))
    assert np.allclose(np.sort_complex(disc.poles()), want, rtol=1e-6, atol=1e-9)
    with pytest.raises(ValueError, match="sample period"):
        lumped_ss(p, dt=0.0)


def test_closed_loop_poles_find_the_thesis_recipes_limit_cycle():
    """On the lumped hand_unit_x: the twin's DOBC and both PIs stable (a marginal pole at z = 1 from unused
    integrators); Figure 4-2's unfiltered previous effort is an integral loop past Q's corner: unstable."""
    model = load_model("hand_unit_x", friction=True)
    plant = lumped_ss(lumped_parameters(model, "x", home_qpos(model)))[[0, 1], [1]]
    for ctl in (twin_dobc(model, "x"), twin_pid(model, "x"), DoublePI(DT)):
        assert closed_loop(plant, ctl, 6.8).stable
    st = closed_loop(plant, thesis_dobc(model, "x", 150.0, "tustin"), 6.8)
    assert not st.stable and st.max_abs_pole > 1.01 and 30.0 < st.pole_hz < 300.0
