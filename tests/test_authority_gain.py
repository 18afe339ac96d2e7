"""The authority gain: its stroke usage off the governor's braking curve, how fast it falls and comes back, the
compiled loop running the same arithmetic, and a controller backing off where its magnet runs out of stroke."""
import numpy as np
import pytest

from controllers.constants import CONTROL_FORCE_CONSTANT_N_PER_A, CONTROL_PEAK_FORCE_N, CONTROL_STROKE_M
from controllers.stroke import AuthorityGain, AuthoritySettings, GovernorSettings, StrokeGovernor
from twin.closed_loop import run
from twin.design.tuning import twin_dobc, twin_pid, twin_shaped_dobc
from twin.errors import DivergenceError
from twin.scenes import load_model
from twin.studies.robustness_families import slow_forcing

DT = 1e-4
LIMIT_A = CONTROL_PEAK_FORCE_N / CONTROL_FORCE_CONSTANT_N_PER_A


def _gain(**settings) -> AuthorityGain:
    gov = StrokeGovernor(DT, stroke_m=CONTROL_STROKE_M, moving_mass_kg=1.0,
                         force_per_amp=CONTROL_FORCE_CONSTANT_N_PER_A, limit_a=LIMIT_A, settings=GovernorSettings())
    gov.reset(1, 2)
    gain = AuthorityGain(DT, gov, AuthoritySettings(**settings))
    gain.reset(1, 2)
    return gain


def test_the_usage_is_where_the_magnet_would_stop_on_the_governors_curve():
    """rho = (|x| + w^2 / (2 a_b)) / S_g with a_b = beta (33 - A) for the 1 kg magnet: outward speed adds its
    braking distance, inward speed adds nothing."""
    gain = _gain()
    gov = gain.governor
    a_b = gov.settings.brake_share * (gov.coil_acc_mps2 - gov.housing_acc[0, 0])
    x, v = 4e-3, 0.2
    rho = gain.usage(np.array([[x, -x]]), np.array([[v, v]]))
    assert rho[0, 0] == pytest.approx((x + v * v / (2 * a_b)) / gov.governed_stroke_m, rel=1e-12)
    assert rho[0, 1] == pytest.approx(x / gov.governed_stroke_m, rel=1e-12)  # at -x moving inwards


def test_the_gain_falls_with_the_excess_usage_and_comes_back_over_the_release_time():
    """At a usage of usage_on + 0.2 the gain falls by 0.2 dt / attack_s per sample (0.04 per 100 samples at the
    0.05 s attack), to no less than 0; below usage_on it climbs at dt / release_s, back to 1 after release_s."""
    gain = _gain(usage_on=0.5, attack_s=0.05, release_s=2.0)
    s_g = gain.governor.governed_stroke_m
    x = np.array([[0.7 * s_g, 0.0]])  # axis 0 at rest at 70 % of the stroke, axis 1 at the centre
    v = np.zeros((1, 2))
    for _ in range(100):
        k = gain(x, v)
    assert k[0, 0] == pytest.approx(1 - 100 * 0.2 * DT / 0.05, rel=1e-9)
    assert k[0, 1] == 1.0
    for _ in range(20000):
        k = gain(x, v)
    assert k[0, 0] == 0.0
    x[:] = 0.0
    for _ in range(10000):
        k = gain(x, v)
    assert k[0, 0] == pytest.approx(0.5, rel=1e-9)  # half the 2 s release
    for _ in range(10001):
        k = gain(x, v)
    assert k[0, 0] == 1.0


def test_bad_settings_are_refused():
    for kw, needle in (({"usage_on": 0.0}, "usage_on"), ({"usage_on": 1.5}, "usage_on"),
                       ({"attack_s": 0.0}, "attack_s"), ({"release_s": float("nan")}, "release_s")):
        with pytest.raises(ValueError, match=needle):
            AuthoritySettings(**kw)


def _controller_state(ctl) -> list[np.ndarray]:
    """Everything a DOBC-family controller carries from one sample to the next."""
    g = ctl.governor
    return [*ctl._state(), g.reader.z, g.envelope, g.housing_acc, ctl.authority.kappa]


@pytest.fixture(scope="module")
def sine_2hz():
    """foup_xy under a 2 Hz sine at the actuation VCAs' full current: the magnets run out of stroke."""
    model = load_model("foup_xy")
    return model, slow_forcing(model, "xy", 1.5)["sine_2hz"]


@pytest.mark.parametrize("make", [twin_pid, twin_dobc, twin_shaped_dobc], ids=["pid", "dobc", "shaped_dobc"])
@pytest.mark.slow
def test_the_compiled_loop_runs_the_authority_gain_sample_for_sample(make, sine_2hz):
    """The gain acts here (the run differs from one without it) and the compiled loop gives the Python loop's
    currents to the last digit (the shaped DOBC's filter sums its Laguerre states in another order there: to
    1e-9 of the peak, as its own equivalence test). After the run the compiled loop leaves the controller as
    the Python loop does: filters, integrators, flags, governor and gain (to 1e-9 of each state's scale for the
    shaped DOBC)."""
    model, cur = sine_2hz
    stepped, native = make(model, "xy"), make(model, "xy")
    python = run(model, cur, stepped, axes="xy", compiled=False)
    compiled = run(model, cur, native, axes="xy", compiled=True)
    if make is twin_shaped_dobc:
        peak = np.abs(python.control_current).max()
        np.testing.assert_allclose(compiled.control_current, python.control_current, rtol=0, atol=1e-9 * peak)
    else:
        np.testing.assert_array_equal(compiled.control_current, python.control_current)
    for want, got in zip(_controller_state(stepped), _controller_state(native), strict=True):
        if make is twin_shaped_dobc:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * max(np.abs(want).max(), 1e-30))
        else:
            np.testing.assert_array_equal(got, want)
    assert native.saturated.tolist() == stepped.saturated.tolist() and not native._fresh
    assert getattr(native, "_k", None) == getattr(stepped, "_k", None)  # the shaped DOBC's sample count
    ungained = make(model, "xy")
    ungained.authority = None
    assert np.abs(run(model, cur, ungained, axes="xy").control_current - compiled.control_current).max() > 0.1


@pytest.mark.parametrize("make", [twin_pid, twin_dobc, twin_shaped_dobc], ids=["pid", "dobc", "shaped_dobc"])
def test_a_diverged_compiled_loop_leaves_the_controller_as_the_python_loop_does(make):
    """0.3 s of a 6 Hz sine, then a disturbance far past the actuation VCA's 10 A (its clamp lifted): the run
    stops with a DivergenceError at the same sample either way, and the controller holds the state its own steps
    reached there, not its reset state (the shaped DOBC's Laguerre sums: to 1e-9 of each state's scale)."""
    model = load_model("foup_xy")
    model.actuator_ctrllimited[:] = 0
    model.actuator_forcelimited[:] = 0
    t = np.arange(6000) * DT
    dist = np.where(t < 0.3, 2.0 * np.sin(2 * np.pi * 6 * t), 1e5)[:, None] * np.array([1.0, 0.5])
    ctls, errors = [], []
    for compiled in (False, True):
        ctl = make(model, "xy")
        with pytest.raises(DivergenceError) as err:
            run(model, dist, ctl, axes="xy", compiled=compiled)
        ctls.append(ctl)
        errors.append(err.value)
    assert str(errors[1]) == str(errors[0]) and errors[1].sample == errors[0].sample > 3000
    stepped, native = ctls
    assert np.abs(stepped.int_hu).max() > 0 and not native._fresh
    for want, got in zip(_controller_state(stepped), _controller_state(native), strict=True):
        if make is twin_shaped_dobc:
            np.testing.assert_allclose(got, want, rtol=0, atol=1e-9 * max(np.abs(want).max(), 1e-30))
        else:
            np.testing.assert_array_equal(got, want)
    assert getattr(native, "_k", None) == getattr(stepped, "_k", None)  # the shaped DOBC's sample count


@pytest.mark.parametrize("make", [twin_pid, twin_dobc, twin_shaped_dobc], ids=["pid", "dobc", "shaped_dobc"])
def test_with_nothing_to_suppress_the_controllers_leave_the_foup_still(make):
    """The magnets rest ~96 um off centre at foup_xy's home. Read from a ring of zero readings and a velocity
    filter started at 0, that offset arrived as a one-sample step: the centring's derivative answered with 0.3 A
    and the FOUP moved 0.005-0.007 m/s^2 with no disturbance (measured). Started at rest, 0.0007-0.0019 m/s^2
    (measured, 0.5 s), in the compiled loop and the Python loop alike (the shaped DOBC's Laguerre sums to 1e-9
    of the peak)."""
    model = load_model("foup_xy")
    runs = [run(model, np.zeros((5000, 2)), make(model, "xy"), axes="xy", compiled=c) for c in (True, False)]
    peak = np.abs(runs[1].control_current).max()  # the shaped DOBC's Laguerre sums: to 1e-9 of the peak
    np.testing.assert_allclose(runs[0].control_current, runs[1].control_current, rtol=0,
                               atol=0.0 if make is not twin_shaped_dobc else 1e-9 * peak)
    assert np.abs(runs[0].foup_acc).max() < 0.004
    assert np.abs(runs[0].control_current).max() < 0.2  # measured 0.004-0.09 A
