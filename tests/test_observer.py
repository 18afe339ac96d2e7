"""Disturbance observers: construction from the nominal TF, discretization to the thesis' printed digits."""
import json

import control
import numpy as np
import pytest
from scipy import signal

from conftest import run_cli
from controllers.observer import discretize, observer_q, observer_tf
from controllers.thesis_models import THESIS_TFS


def _monic_factors(tf):
    num = np.squeeze(tf.num[0][0])
    den = np.squeeze(tf.den[0][0])
    return num / num[0], den / den[0]


def test_inverting_eq_3_8_gives_the_structure_of_eq_4_1():
    """3.8's zero pair s^2+3.23s+661.9 cancels its pole pair s^2+2.18s+626.4; the other pole pair is
    inverted and (s+150)^2 makes it proper: eq 4.1 exactly, up to Gain_2."""
    num, den = _monic_factors(observer_tf(THESIS_TFS["3.8"].tf, 150.0))
    np.testing.assert_allclose(num, [1, 25.55, 4411], rtol=1e-9)
    np.testing.assert_allclose(den, [1, 300, 22500], rtol=1e-12)


def test_inverting_eq_3_12_gives_the_structure_of_eq_4_7():
    """3.12: the 3.2/3.6 Hz pair cancels; what is left has eq 4.7's form (the thesis' 4.7 comes from a
    slightly different fit: 2.3 vs 2, 14.4 vs 14, 1.19 vs 1.3)."""
    num, den = _monic_factors(observer_tf(THESIS_TFS["3.12"].tf, 80.0))
    np.testing.assert_allclose(num, np.polymul([1, 2, 1109], [1, 14, 3253]), rtol=1e-9)
    np.testing.assert_allclose(den, np.polymul([1, 1.3, 1289], [1, 160, 6400]), rtol=1e-9)


def test_eq_4_1_by_tustin_at_10_khz_is_eq_4_3_to_the_printed_digits():
    d = discretize(THESIS_TFS["4.1"].tf, 1e-4, "tustin")
    # eq 4.3: I[k] = 1.970223 I[k-1] - 0.970445 I[k-2] + Gain_4 (0.986436 x[k] - 1.970312 x[k-1] + 0.983919 x[k-2])
    np.testing.assert_allclose(d.a, [1.0, -1.970223, 0.970445], atol=5e-7)
    np.testing.assert_allclose(d.b, [0.986436, -1.970312, 0.983919], atol=5e-7)


def test_eq_4_7_by_zoh_at_10_khz_is_eq_4_8():
    """Eq 4.8's printed 10 digits carry Matlab's rounding: the ZOH denominator is exactly
    prod(z - e^{p T}) over 4.7's poles, which (40-digit arithmetic) is
    [1, -3.9839319075, 5.9518742445, -3.9519525521, 0.9840102159]; the print differs from it by up
    to 7.5e-7. So: equal to 1e-6 absolute, and equal to the exact pole map to 1e-12."""
    d = discretize(THESIS_TFS["4.7"].tf, 1e-4, "zoh")
    np.testing.assert_allclose(d.a, [1.0, -3.983931656, 5.9518734899, -3.9519517973, 0.9840099642], atol=1e-6)
    np.testing.assert_allclose(d.a, [1.0, -3.9839319075375763, 5.951874244544294, -3.9519525520578727,
                                     0.9840102158720356], atol=1e-12)
    printed_b = np.array([0.715853206, -2.8621849758, 4.2914668615, -2.8597916022, 0.7146565108])
    np.testing.assert_allclose(d.b / d.b[0], printed_b / printed_b[0], atol=1e-5)  # up to Gain_4


@pytest.mark.parametrize("eq,method", [("4.1", "tustin"), ("4.1", "zoh"), ("4.7", "tustin"), ("4.7", "zoh")])
def test_discretization_keeps_dc_gain_maps_poles_and_sections_match(eq, method):
    tf = THESIS_TFS[eq].tf
    dt = 1e-4
    d = discretize(tf, dt, method)
    # DC gain kept by c2d: exactly by the sections; the direct form's a(1) = prod(1 - p) ~ 1e-12 loses
    # digits to cancellation, which is why the thesis asks for 1e-13 fixed point and an FPGA wants SOS
    sos_dc = np.prod([np.sum(s[:3]) / np.sum(s[3:]) for s in d.sos])
    assert sos_dc == pytest.approx(control.dcgain(tf), rel=1e-9)
    assert np.polyval(d.b, 1.0) / np.polyval(d.a, 1.0) == pytest.approx(control.dcgain(tf), rel=1e-5)
    p = np.roots(np.squeeze(tf.den[0][0]))
    mapped = np.exp(p * dt) if method == "zoh" else (1 + p * dt / 2) / (1 - p * dt / 2)
    # poles at z = e^{pT} (ZOH) or the bilinear image (Tustin): a is their polynomial, and so is the
    # product of the sections' denominators (rooting a would split 4.7's double pole at -80 by ~1e-6)
    np.testing.assert_allclose(d.a, np.real(np.poly(mapped)), atol=1e-12)
    den = np.array([1.0])
    for s in d.sos:
        den = np.polymul(den, s[3:])
    np.testing.assert_allclose(np.trim_zeros(den, "b")[:len(d.a)], d.a, atol=1e-12)
    w = np.array([1e-4, 1e-2, 0.3, 2.0])
    _, h_ba = signal.freqz(d.b, d.a, worN=w)
    _, h_sos = signal.sosfreqz(d.sos, worN=w)
    np.testing.assert_allclose(h_sos, h_ba, rtol=1e-5)


def test_table_4_1_theoretical_lag_of_the_low_pass():
    # Table 4.1: 126.3 deg at 296.5 rad/s, 141.7 deg at 432.3 rad/s for 1 / (s + 150)^2
    for w, lag in ((296.5, 126.3), (432.3, 141.7)):
        assert -np.degrees(np.angle(1 / (1j * w + 150) ** 2)) == pytest.approx(lag, abs=0.05)


def test_observer_cli_prints_the_contract_json(capfd):
    r = run_cli(capfd, "observer", "--eq", "4.1", "--method", "tustin")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert set(out) >= {"b", "a", "sos", "dt"} and out["a"][0] == 1.0 and out["dt"] == 1e-4
    r = run_cli(capfd, "observer", "--eq", "9.9", "--method", "zoh")
    assert r.returncode == 2 and "4.1" in r.stderr
    # matched keeps the continuous DC gain (eq 4.7: 3.587e6 / 8.275e6 = 0.4334); the direct form at 10 kHz
    # loses ~5 digits of it (docs/discretization.md), hence the tolerance
    r = run_cli(capfd, "observer", "--eq", "4.7", "--method", "matched")
    assert r.returncode == 0, r.stderr
    out = json.loads(r.stdout)
    assert sum(out["b"]) / sum(out["a"]) == pytest.approx(float(np.real(THESIS_TFS["4.7"].tf(0))), rel=1e-4)


def test_observer_q_is_the_low_pass_built_into_the_observer():
    """Eq 4.1 has (s + 150)^2: its Q is (150 / (s + 150))^2, unit DC gain (the textbook DOB filters the
    previous control effort by it)."""
    q = observer_q(observer_tf(THESIS_TFS["3.8"].tf, 150.0), 150.0)
    assert control.dcgain(q) == pytest.approx(1.0)
    np.testing.assert_allclose(np.sort(np.real(control.poles(q))), [-150.0, -150.0], atol=1e-3)


def test_the_observer_as_a_python_control_tf_and_as_a_file(tmp_path, capfd):
    """``DiscreteObserver.tf()`` is eq 4.3 as a discrete control.TransferFunction with eq 4.1's DC gain (Tustin
    keeps it); ``--out`` writes the JSON the command prints, with its units block first."""
    obs = discretize(THESIS_TFS["4.1"].tf, 1e-4, "tustin")
    tf = obs.tf()
    assert isinstance(tf, control.TransferFunction) and tf.dt == 1e-4
    assert tf.dcgain() == pytest.approx(float(np.real(THESIS_TFS["4.1"].tf(0))), rel=1e-9)
    r = run_cli(capfd, "observer", "--eq", "4.1", "--method", "tustin", "--out", tmp_path / "obs")
    assert r.returncode == 0
    written = json.loads((tmp_path / "obs" / "observer.json").read_text())
    assert list(written)[0] == "units" and written["units"]["dt"] == "s"
    assert {k: v for k, v in written.items() if k != "units"} == json.loads(r.stdout)
