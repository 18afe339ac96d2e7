"""Future work 7: Tustin, ZOH and matched observers against analytic truths, and what ZOH's old sections did."""

import control
import numpy as np
import pytest
from scipy import signal

from conftest import run_cli
from controllers.observer import METHODS, discretize, section_chain, zoh_zeros
from controllers.thesis_models import THESIS_TFS
from twin.scenes import load_model
from twin.studies import discretization as ds

DT = 1e-4  # the thesis' 10 kHz FPGA loop
# sos2zpk warns on a delay section [0, b1, b2] (leading zero numerator coefficient): expected here
pytestmark = pytest.mark.filterwarnings("ignore:Badly conditioned filter coefficients")


@pytest.fixture(scope="module")
def models():
    return {s: load_model(s) for s in ("hand_unit_x", "foup_x", "foup_xy")}


@pytest.fixture(scope="module")
def cases(models):
    return {c.name: c for c in ds.observer_cases(models)}


def _sos_response(sos, w):
    return signal.sosfreqz(sos, worN=w * DT)[1]


def test_zoh_zero_of_a_lead_lag_is_its_closed_form():
    """(s + a)/(s + b) = 1 + (a - b)/(s + b); ZOH: 1 + (a - b)/b (1 - e^{-bT})/(z - e^{-bT}), so the zero is
    z0 = e^{-bT} - (a - b)/b (1 - e^{-bT}) (textbook step-invariant sampling)."""
    a, b = 2 * np.pi * 5.0, 2 * np.pi * 50.0
    e = np.exp(-b * DT)
    z0 = e - (a - b) / b * (1 - e)
    z = zoh_zeros(control.tf([1, a], [1, b]), DT)
    assert len(z) == 1 and abs(1 - z[0]) == pytest.approx(1 - z0, rel=1e-9)


def test_zoh_of_a_double_low_pass_has_its_sampling_zero_and_one_delay():
    """(a/(s + a))^2 by ZOH: numerator (1 - e - aTe) z + (e^2 - e + aTe), e = e^{-aT}: one zero (near -1, the
    sampling zero of relative degree 2) and one sample of delay."""
    a = 300.0
    e = np.exp(-a * DT)
    z0 = -(e * e - e + a * DT * e) / (1 - e - a * DT * e)
    q = control.tf([a * a], [1, 2 * a, a * a])
    np.testing.assert_allclose(zoh_zeros(q, DT), [z0], rtol=1e-9)
    d = discretize(q, DT, "zoh")
    zd, pd, _ = signal.sos2zpk(d.sos)
    assert len(pd) == 2 and np.sum(np.abs(zd) > 1e-12) == 1 and np.sum(np.abs(zd) < 1e-12) == 1  # z^-1 delay
    assert np.sum(d.sos[:, :3]) / np.sum(d.sos[:, 3:]) == pytest.approx(1.0, rel=1e-9)


def test_foup_x_observer_zoh_sections_are_its_sampled_state_space_and_the_rooted_ones_were_not(cases):
    """The twin's 6th-order foup_x observer, zeros within 1e-2 of z = 1: the new ZOH sections reproduce the
    sampled state space to 1e-6 up to 0.45 fs and are step invariant (ZOH's defining property); the old
    sections, zeros rooted from the sampled numerator, were more than 100 % off."""
    do = cases["twin_foup_x"].observer
    w = 2 * np.pi * np.geomspace(0.1, 0.45 / DT, 300)
    chain = section_chain(do)
    np.testing.assert_allclose(chain(1j * w), do(1j * w), rtol=1e-9)  # the realization is the observer
    exact = ds.exact_response(do, DT, "zoh", w)
    sos = discretize(do, DT, "zoh").sos
    assert np.max(np.abs(_sos_response(sos, w) / exact - 1)) < 1e-6
    assert np.max(np.abs(_sos_response(ds.rooted_zoh(do, DT), w) / exact - 1)) > 1.0
    t = np.arange(2000) * DT
    _, y = control.step_response(chain, T=t)
    np.testing.assert_allclose(signal.sosfilt(sos, np.ones_like(t)), y, atol=1e-9 * np.max(np.abs(y)))


@pytest.mark.parametrize("name", ["eq_4.1", "eq_4.7", "twin_foup_x", "twin_foup_xy"])
@pytest.mark.parametrize("method", METHODS)
def test_poles_map_exactly_and_dc_gain_is_kept(cases, name, method):
    for tf in (cases[name].observer, cases[name].q):
        p = np.roots(np.squeeze(tf.den[0][0]))
        mapped = (1 + p * DT / 2) / (1 - p * DT / 2) if method == "tustin" else np.exp(p * DT)
        sos = discretize(tf, DT, method).sos
        _, pd, _ = signal.sos2zpk(sos)
        # each mapped pole has a section pole within 1e-6 (the double pole of Q splits by ~1e-6 when rooted)
        assert max(np.min(np.abs(pd - m)) for m in mapped) < 1e-6
        assert np.prod(np.sum(sos[:, :3], axis=1) / np.sum(sos[:, 3:], axis=1)) == pytest.approx(control.dcgain(tf),
                                                                                                  rel=1e-9)


@pytest.mark.parametrize("name", ["eq_4.1", "eq_4.7", "twin_foup_x", "twin_foup_xy"])
def test_tustin_is_the_continuous_response_at_the_warped_frequency(cases, name):
    """Bilinear map: H_d(e^{jwT}) = H_c(j (2/T) tan(wT/2)); the warp is 3.4 % in frequency at 1 kHz."""
    w = 2 * np.pi * np.geomspace(0.1, 0.45 / DT, 300)
    for tf in (cases[name].observer, cases[name].q):
        h = _sos_response(discretize(tf, DT, "tustin").sos, w)
        np.testing.assert_allclose(h, tf(1j * 2 / DT * np.tan(w * DT / 2)), rtol=1e-8)


@pytest.mark.parametrize("name", ["eq_4.1", "eq_4.7", "twin_foup_x", "twin_foup_xy"])
def test_zoh_observer_is_its_feedthrough_now_and_the_rest_half_a_sample_late(cases, name):
    """ZOH keeps the direct term D and samples the strictly proper rest as a staircase, which lags it by
    half a sample: H_zoh ~ D + (H_c - D) e^{-jwT/2}. For Q (D = 0) the rest of the error is the hold's
    sinc, (wT)^2/24. Tustin and matched stay within 1 % of the continuous observer up to 1 kHz."""
    w = 2 * np.pi * np.geomspace(0.1, 1000.0, 300)
    case = cases[name]
    do_d = float(np.squeeze(control.ss(section_chain(case.observer)).D))
    hc = case.observer(1j * w)
    h = _sos_response(discretize(case.observer, DT, "zoh").sos, w)
    assert np.max(np.abs(h / (do_d + (hc - do_d) * np.exp(-0.5j * w * DT)) - 1)) < 0.01
    hq = _sos_response(discretize(case.q, DT, "zoh").sos, w)
    assert np.all(np.abs(hq / (case.q(1j * w) * np.exp(-0.5j * w * DT)) - 1) < (w * DT) ** 2 / 20)
    for method in ("tustin", "matched"):
        assert np.max(np.abs(_sos_response(discretize(case.observer, DT, method).sos, w) / hc - 1)) < 0.01


def test_matched_maps_finite_zeros_and_puts_the_zeros_at_infinity_at_minus_one(cases):
    case = cases["twin_foup_x"]
    zd, pd, _ = signal.sos2zpk(discretize(case.observer, DT, "matched").sos)
    zc = np.roots(np.squeeze(case.observer.num[0][0]))
    assert max(np.min(np.abs(zd - np.exp(z * DT))) for z in zc) < 1e-9
    zq, _, _ = signal.sos2zpk(discretize(case.q, DT, "matched").sos)
    np.testing.assert_allclose(zq, [-1.0, -1.0], atol=1e-12)
    # a biproper observer has no zero at infinity: then it is python-control's matched exactly
    d = discretize(THESIS_TFS["4.1"].tf, DT, "matched")
    ref = control.sample_system(THESIS_TFS["4.1"].tf, DT, method="matched")
    np.testing.assert_allclose(d.a, np.squeeze(ref.den[0][0]) / np.squeeze(ref.den[0][0])[0], atol=1e-12)
    np.testing.assert_allclose(d.b, np.squeeze(ref.num[0][0]) / np.squeeze(ref.den[0][0])[0], rtol=1e-9)


@pytest.mark.parametrize("method", METHODS)
def test_sections_and_direct_form_are_the_same_filter(cases, method):
    """Same response where the direct form can be evaluated (eqs 4.1, 4.7); for the 6th-order foup_x
    observer, where evaluating b/a at 10 kHz loses every digit, the same coefficients."""
    w = np.array([1e-4, 1e-2, 0.3, 2.0]) / DT
    for eq in ("4.1", "4.7"):
        d = discretize(THESIS_TFS[eq].tf, DT, method)
        np.testing.assert_allclose(_sos_response(d.sos, w), signal.freqz(d.b, d.a, worN=w * DT)[1], rtol=1e-5)
    d = discretize(cases["twin_foup_x"].observer, DT, method)
    b, a = np.array([1.0]), np.array([1.0])
    for sec in d.sos:
        b, a = np.polymul(b, sec[:3]), np.polymul(a, sec[3:])
    n = len(d.a)
    np.testing.assert_allclose(a[:n], d.a, atol=1e-12)
    np.testing.assert_allclose(b[:n], d.b, atol=1e-9 * np.max(np.abs(d.b)))


def test_lumped_closed_loop_per_method_and_sample_period(models):
    """On foup_x's lumped model at 10 kHz the twin DOBC is stable sampled by every method and was unstable
    (a 2.9 Hz pole outside the unit circle) with the rooted ZOH sections; at 250 Hz the ZOH half-sample lag
    takes most of the damping of hand_unit_x's 3.9 Hz mode, Tustin and matched keep it."""
    table = ds.stability_table(models["foup_x"], dts=(1e-4,))
    assert all(table[m][0]["stable"] for m in METHODS)
    assert not table["zoh_rooted"][0]["stable"]
    assert table["zoh_rooted"][0]["min_zeta_hz"] == pytest.approx(2.9, abs=0.3)
    slow = ds.stability_table(models["hand_unit_x"], dts=(4e-3,), variants=METHODS)
    assert all(slow[m][0]["stable"] for m in METHODS)
    assert slow["zoh"][0]["min_zeta"] < 0.5 * min(slow["tustin"][0]["min_zeta"], slow["matched"][0]["min_zeta"])


def test_unknown_method_and_bad_scene_are_refused(capfd):
    with pytest.raises(ValueError, match="tustin, zoh, matched"):
        discretize(THESIS_TFS["4.1"].tf, DT, "bilinear")
    r = run_cli(capfd, "run", "discretization", "--scene", "nope")
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
