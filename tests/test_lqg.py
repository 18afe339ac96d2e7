"""The Kalman filter / LQG of controllers/lqg.py and twin/design/lqg_plant.py: textbook truths and the twin."""
import json

import mujoco
import numpy as np
import pytest

from conftest import read_result, run_cli
from controllers.constants import ACCELEROMETER_NOISE_MPS2
from controllers.lqg import LQGController, LQGWeights, accel_filter, design, disturbance_model, lumped_plant
from sysid.csvio import current_csv_text
from twin import closed_loop
from twin.closed_loop import run
from twin.design.tuning import twin_lqg
from twin.parameters import lumped_parameters
from twin.scenes import home_qpos, load_model
from twin.sensors import MeasurementModel, PositionSensor
from twin.studies.foup_xy_advanced import estimate_accuracy

DT = 1e-4


@pytest.fixture(scope="module")
def lumped():
    model = load_model("foup_x")
    return lumped_plant([lumped_parameters(model, "x", home_qpos(model))], DT)


def closed_loop_matrix(d, ctl_factory):
    """The design plant with the controller and the one-sample reading delay, column by column."""
    A, B, C, D = d.A, d.B, d.C, d.D
    nx, m = A.shape[0], B.shape[1]
    ctl = ctl_factory()
    ctl.reset(1)
    parts = lambda: [ctl.xh, ctl.xf, ctl.u_prev]  # noqa: E731
    sizes = [p.size for p in parts()]
    ny = C.shape[0]
    ns = nx + ny + sum(sizes)
    M = np.zeros((ns, ns))
    eps = 1e-9  # small enough that the stroke governor and the limit stay out of it
    for j in range(ns):
        s = np.zeros(ns)
        s[j] = eps
        ctl.reset(1)
        off = nx + ny
        for p, k in zip(parts(), sizes):
            p.reshape(-1)[:] = s[off:off + k]
            off += k
        y = s[nx:nx + ny]
        u = ctl.step(y[None, :m], y[None, m:2 * m], y[None, 2 * m:]).copy()[0]
        # the design model's acceleration row is the filtered one: feed the controller the raw reading
        M[:, j] = np.concatenate([A @ s[:nx] + B @ u, C @ s[:nx] + D @ u] + [p.reshape(-1) for p in parts()]) / eps
    return M


def test_disturbance_model_has_no_dc_when_band_pass():
    """zeta > 0: the process is white noise through 2 zeta w s / (s^2 + 2 zeta w s + w^2) (per unit of w's
    gain w): zero at DC, its largest gain at the centre frequency; zeta = 0: a low-pass with a DC part."""
    f0 = 9.0
    a, b, c = disturbance_model(LQGWeights(disturbance_hz=f0, disturbance_zeta=0.7))
    h = lambda f: c @ np.linalg.solve(2j * np.pi * f * np.eye(len(a)) - a, b)  # noqa: E731
    assert abs(h(0.0)) < 1e-12
    f = np.linspace(0.5, 50, 400)
    mags = np.abs([h(x) for x in f])
    assert f[np.argmax(mags)] == pytest.approx(f0, abs=0.2)
    assert abs(h(f0)) == pytest.approx(1 / (2 * np.pi * f0), rel=1e-9)  # 2 zeta w s / (2 zeta w s) / w at s = jw
    a0, b0, c0 = disturbance_model(LQGWeights(disturbance_hz=f0, disturbance_zeta=0.0))
    assert abs(c0 @ np.linalg.solve(-a0, b0)) == pytest.approx(1 / (2 * np.pi * f0))


def test_accel_filter_unit_dc_and_corner():
    Af, bf, cf, df = accel_filter(1000.0, DT)
    h = lambda f: cf @ np.linalg.solve(np.exp(2j * np.pi * f * DT) * np.eye(2) - Af, bf) + df  # noqa: E731
    assert abs(h(0.0)) == pytest.approx(1.0, abs=1e-12)
    # Tustin without prewarping: the -3 dB point moves to (fs/pi) atan(pi f_c / fs) = 970 Hz
    fw = np.arctan(np.pi * 1000.0 * DT) / (np.pi * DT)
    assert abs(h(fw)) == pytest.approx(1 / np.sqrt(2), rel=1e-6)


def test_lqg_stabilizes_its_design_model(lumped):
    """Separation principle: LQR and Kalman predictor each stable -> the loop with the delay is stable."""
    d = design(lumped, LQGWeights())
    assert np.max(np.abs(np.linalg.eigvals(d.A - d.B @ d.K))) < 1.0
    assert np.max(np.abs(np.linalg.eigvals(d.F))) < 1.0
    M = closed_loop_matrix(d, lambda: LQGController(d))
    assert np.max(np.abs(np.linalg.eigvals(M))) < 1.0


def test_kalman_filter_sees_the_foup_on_the_twin():
    """Future work 5: the FOUP acceleration from hand-unit encoder, magnet encoder and accelerometer only,
    on the twin (friction on, quantized encoders, noisy accelerometer): measured relative RMS error 0.53 %,
    correlation 0.99999; held at about twice the error."""
    model = load_model("foup_x", friction=True)
    t = np.arange(int(0.8 / DT)) * DT
    cur = (0.6 * np.sin(2 * np.pi * 9.0 * t) * np.exp(-t / 0.3))[:, None]
    ctl = twin_lqg(model, "x")
    ctl.record(len(cur))
    r = run(model, cur, ctl, axes="x")
    acc = estimate_accuracy(r, ctl.estimate_log)["x"]
    assert acc["correlation"] > 0.9999
    assert acc["relative_rms_error"] < 0.011
    assert r.end_stop_hits == 0


def test_controller_reads_the_accelerometer():
    """A controller with reads_acceleration gets the hand unit's acceleration, one sample late, with the
    accelerometer's white noise (0.01 m/s^2 RMS, seeded)."""
    class Probe:
        reads_acceleration = True
        limit = 1.0

        def reset(self, batch=1):
            self.seen = []

        def step(self, x_hu, x_mm, a_hu):
            self.seen.append(a_hu[0, 0])
            return np.zeros((1, 1))

    model = load_model("foup_x")
    t = np.arange(3000) * DT
    cur = (0.5 * np.sin(2 * np.pi * 8.0 * t))[:, None]
    p1, p2 = Probe(), Probe()
    run(model, cur, p1, axes="x", accel_seed=3)
    run(model, cur, p2, axes="x", accel_seed=3)
    assert p1.seen == p2.seen  # same seed, same readings
    data_model = load_model("foup_x")
    data = mujoco.MjData(data_model)
    data.qpos[:] = home_qpos(data_model)
    mujoco.mj_forward(data_model, data)
    row = data_model.sensor_adr[data_model.sensor("hand_unit_acc").id]
    rest = data.sensordata[row]
    true = []
    for k in range(len(cur)):
        data.ctrl[data_model.actuator("disturbance_x").id] = cur[k, 0]
        mujoco.mj_step(data_model, data)
        true.append(data.sensordata[row] - rest)
    noise = np.array(p1.seen[1:]) - np.array(true[:-1])  # one sample late
    assert np.std(noise) == pytest.approx(ACCELEROMETER_NOISE_MPS2, rel=0.1)
    assert abs(np.mean(noise)) < 4 * ACCELEROMETER_NOISE_MPS2 / np.sqrt(len(noise))


def test_with_nothing_to_suppress_the_lqg_leaves_the_foup_still():
    """foup_xy's home pose rests each magnet ~96 um off its centre. Read as a deviation of the design's state,
    that offset made the LQG kick its coils at 4.4 A from the first sample and shake the FOUP to 0.37 m/s^2
    with no disturbance at all (measured); regulated about the magnets' home readings, and with its velocity
    filter started at the first reading, 0.0006 / 0.0011 m/s^2 (measured: the accelerometer's noise and the
    encoder's counts)."""
    model = load_model("foup_xy")
    ctl = twin_lqg(model, "xy")
    assert np.all(np.abs(np.abs(ctl.magnet_rest_m) - 96e-6) < 5e-6)
    r = run(model, np.zeros((3000, 2)), ctl, axes="xy")
    assert np.abs(r.foup_acc).max() < 0.0025
    assert np.abs(r.control_current).max() < 0.07  # measured 0.034 A


@pytest.mark.parametrize("field", ["stroke_scale_m", "disturbance_hz", "accel_noise_mps2"])
def test_bad_weights_are_refused(field):
    with pytest.raises(ValueError, match=field):
        LQGWeights(**{field: -1.0})


@pytest.mark.slow
def test_scenario_writes_kalman_accuracy(tmp_path, capfd):
    dt = DT
    t = np.arange(int(1.2 / dt)) * dt
    cur = 0.5 * np.sin(2 * np.pi * 9.0 * t) * np.exp(-t / 0.2)
    csv = tmp_path / "current.csv"
    csv.write_text(current_csv_text(t, np.column_stack([cur, 0.6 * cur])))
    out = tmp_path / "out"
    proc = run_cli(capfd, "run", "foup_xy_advanced", "--current", str(csv), "--no-bound", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    res = read_result(out / "results.json")
    assert res["main_controller"] == "shaped_dobc" and set(res["runs"]) == {"open_loop", "dobc", "lqg", "shaped_dobc"}
    assert res["kalman_foup_estimate"]["x"]["correlation"] > 0.98
    assert (out / "foup_xy_advanced.png").stat().st_size > 0


@pytest.mark.parametrize("content", ["{}", json.dumps({"filter": {"theta": [[0.5, 0.0]], "pole_hz": [8.0],
                                                                  "sizes": [1], "dt_s": 1e-4}})])
def test_scenario_refuses_a_bad_filter_file(tmp_path, content, capfd):
    """Not a filter, or a one-axis filter for the two-axis scene: one line, nothing written."""
    bad = tmp_path / "f.json"
    bad.write_text(content)
    out = tmp_path / "out"
    proc = run_cli(capfd, "run", "foup_xy_advanced", "--filter", str(bad), "--out", str(out))
    assert proc.returncode == 2 and "f.json" in proc.stderr and "\n" not in proc.stderr.strip()
    assert not out.exists()


def test_controller_state_space_reproduces_the_controllers_steps(lumped):
    """``LQGDesign.controller_ss()`` is the law ``LQGController.step`` runs: on readings small enough that the
    stroke governor and the current limit stay out (1e-8 m, 1e-4 m/s^2), the two agree sample by sample."""
    d = design(lumped, LQGWeights())
    sys_c = d.controller_ss()
    assert sys_c.dt == DT and sys_c.ninputs == 3 and sys_c.noutputs == 1
    ctl = LQGController(d)
    ctl.reset(1)
    rng = np.random.default_rng(3)
    y = rng.normal(size=(400, 3)) * [1e-8, 1e-8, 1e-4]
    x = np.zeros(sys_c.nstates)
    for k in range(len(y)):
        want = ctl.step(y[k:k + 1, :1], y[k:k + 1, 1:2], y[k:k + 1, 2:])[0, 0]
        got = (sys_c.C @ x + sys_c.D @ y[k])[0]
        x = sys_c.A @ x + sys_c.B @ y[k]
        assert got == pytest.approx(want, rel=1e-9, abs=1e-15)


def _slow_and_rings(n: int) -> np.ndarray:
    """Both axes: a 2 Hz sine at the actuation VCAs' full 10 A (the stroke governor and the authority gain act)
    over 9 / 12 Hz decaying rings."""
    t = np.arange(n) * DT
    return np.column_stack([10.0 * np.sin(2 * np.pi * 2.0 * t) + 0.8 * np.sin(2 * np.pi * 9.0 * t) * np.exp(-t / 0.2),
                            10.0 * np.cos(2 * np.pi * 2.0 * t) + 0.6 * np.sin(2 * np.pi * 12.0 * t) * np.exp(-t / 0.2)])


def test_the_compiled_lqg_runs_the_controllers_law():
    """The LQG through the compiled kernels is :class:`LQGController` stepped from Python, on an input (2 Hz at
    10 A) that takes the magnets to their governed stroke, past where the authority gain backs off; the same FOUP
    estimate, and the controller left in the same state.
    Unquantized readings, so that a rounding difference is not amplified (see the test after next): the two sum the
    matrix products in different orders (numpy's BLAS groups them its own way). Measured at most 1.6e-10 A apart,
    the FOUP 2.8e-10 m/s^2 (of 25 m/s^2: it strikes its clamp ends), the estimates 3.6e-12 m/s^2; held at about
    twice that."""
    model = load_model("foup_xy")
    cur = _slow_and_rings(5000)
    runs, logs, ctls = [], [], []
    for compiled in (True, False):
        ctl = twin_lqg(model, "xy")
        ctl.record(len(cur))
        if compiled:  # the compiled run must not step the numpy law
            ctl.step = lambda *a: pytest.fail("the compiled loop called LQGController.step")
        runs.append(run(model, cur, ctl, axes="xy", quantize=False, compiled=compiled))
        logs.append(ctl.estimate_log)
        ctls.append(ctl)
    fast, slow = runs
    # the magnets ride to their governed stroke (measured 0.996 / 0.952 of it), past the authority gain's 0.6
    assert np.all(np.abs(slow.moving_mass).max(axis=0) > 0.9 * ctl.governor.governed_stroke_m)
    assert np.abs(fast.control_current - slow.control_current).max() < 4e-10
    assert np.abs(fast.foup_acc - slow.foup_acc).max() < 6e-10
    assert np.abs(logs[0] - logs[1]).max() < 1e-11 and np.abs(logs[1]).max() > 0.1
    # and leaves the controller as its own steps do: predictor state, last currents, last estimate
    for get in (lambda c: c.xh, lambda c: c.u_prev, lambda c: c.vel_mm, lambda c: c.foup_acc_estimate,
                lambda c: c.governor.envelope, lambda c: c.governor.reader.z, lambda c: c.authority.kappa):
        a, b = get(ctls[0]), get(ctls[1])
        assert np.abs(a - b).max() < 1e-9 * max(np.abs(b).max(), 1.0)
    # not the reset state: at the end the gain is backed off (measured kappa 0 / 0.016), the envelope 1.5 / 6.3 m/s^2
    assert ctls[0].authority.kappa.max() < 0.1 and ctls[0].governor.envelope.min() > 0.5


def test_the_compiled_lqg_reads_a_filtered_sensor_two_samples_late_as_the_controller_does():
    """The same agreement with a two-sample loop delay (the encoders' and the accelerometer's rings), another
    accelerometer noise seed, and a hand-unit position sensor with a 2 kHz front end and noise (unquantized):
    measured 5.7e-11 A apart, held at 1.2e-10 A; the readings the law got are the same to 3e-16 m, and differ
    from the true hand unit by up to 22 um (the sensor acts)."""
    model = load_model("foup_xy")
    cur = _slow_and_rings(2000)
    meas = MeasurementModel(model, seed=5, delay_samples=2)
    sensor = PositionSensor(quantum_m=0.0, noise_density_m_rthz=2e-9, bandwidth_hz=2000.0, order=2, seed=3)
    fast, slow = (run(model, cur, twin_lqg(model, "xy"), axes="xy", quantize=False, compiled=c, measurement=meas,
                      sensor=sensor) for c in (True, False))
    assert np.abs(fast.control_current - slow.control_current).max() < 1.2e-10
    assert np.abs(slow.control_current).max() > 1.0
    seen = fast.extra["measured_hand_unit"]
    assert np.abs(seen - slow.extra["measured_hand_unit"]).max() < 1e-14
    assert np.abs(seen - fast.hand_unit).max() > 5e-6


def test_between_encoder_counts_a_perturbation_grows_at_the_lqgs_unstable_pole():
    """The LQG's own law has an unstable pair (largest |pole| 1.0457 per sample: e-fold in 2.2 ms). In the loop
    it is held through the readings; with the encoders' 1.25 um counts, a perturbation too small to change a
    count is not seen and grows as that pair does. 1e-9 A added to one sample of the disturbance: measured,
    the current differs by 1e-9 A after 12 ms and 1e-6 A after 29 ms, growing at 0.90 of ln|pole| per sample in
    between, and by 0.37 A within 0.3 s. With unquantized readings the same perturbation stays below 1.8e-10 A
    (measured). The same input twice gives the same run, bit for bit."""
    model = load_model("foup_xy")
    d = twin_lqg(model, "xy").design
    ln_pole = np.log(np.abs(np.linalg.eigvals(d.F - d.G @ d.K)).max())
    assert ln_pole == pytest.approx(0.0447, abs=0.001)
    t = np.arange(3000) * DT
    cur = np.column_stack([0.8 * np.sin(2 * np.pi * 9.0 * t) * np.exp(-t / 0.2),
                           0.6 * np.sin(2 * np.pi * 12.0 * t) * np.exp(-t / 0.2)])
    nudged = cur.copy()
    nudged[10, 0] += 1e-9
    gap = {}
    for quantize in (True, False):
        a, b = (run(model, c, twin_lqg(model, "xy"), axes="xy", quantize=quantize) for c in (cur, nudged))
        gap[quantize] = np.abs(a.control_current - b.control_current).max(axis=1)
    assert np.array_equal(run(model, cur, twin_lqg(model, "xy"), axes="xy", quantize=False).control_current,
                          a.control_current)
    assert gap[False].max() < 4e-10
    g = gap[True]
    assert g.max() > 0.1
    k0, k1 = int(np.argmax(g > 1e-9)), int(np.argmax(g > 1e-6))  # above the perturbation's direct response
    slope = np.polyfit(np.arange(k0, k1), np.log(g[k0:k1]), 1)[0]
    assert 0.8 < slope / ln_pole < 1.0


def test_the_lqg_kernels_called_from_python_step_as_the_compiled_loop(monkeypatch):
    """Where MuJoCo's ``mj_step`` cannot be called from compiled code, the same kernels run from Python: the same
    run bit for bit, poses included."""
    model = load_model("foup_xy")
    cur = _slow_and_rings(2000)
    native = run(model, cur, twin_lqg(model, "xy"), axes="xy", pose_every=250)
    monkeypatch.setattr(closed_loop, "MJ_STEP", None)
    stepped = run(model, cur, twin_lqg(model, "xy"), axes="xy", pose_every=250)
    for name in ("hand_unit", "moving_mass", "foup_acc", "control_current"):
        assert np.array_equal(getattr(native, name), getattr(stepped, name)), name
    assert np.array_equal(native.extra["poses"]["xpos"], stepped.extra["poses"]["xpos"])
    assert len(native.extra["poses"]["t"]) == 8
