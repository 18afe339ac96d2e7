"""Conditioning a measured record (thesis Appendix D): offset and drift removed, high-passed, tapered to rest.

Each record here is made in the test, with a known offset, drift, sample rate or spectrum; the conditioned
record must start and end at rest, carry no mean and no net velocity, and report what was removed.
"""
import numpy as np
import pytest
from scipy import integrate, signal

from sysid.conditioning import band_shares, condition_reference, describe, displacement_bands_hz
from sysid.plant import InputError


def _rings(fs_hz: float, duration_s: float = 3.0) -> tuple[np.ndarray, np.ndarray]:
    """Two axes of decaying 6 / 9 Hz rings, the same continuous signal at any sample rate."""
    t = np.arange(int(round(duration_s * fs_hz))) / fs_hz
    a = np.column_stack([np.exp(-((t - 1.2) / 0.4) ** 2) * np.sin(2 * np.pi * 6 * t),
                         0.7 * np.exp(-((t - 1.8) / 0.3) ** 2) * np.cos(2 * np.pi * 9 * t)])
    return t, a


def _at_rest(c, tol_mps2: float) -> None:
    a, dt = c.acc, c.t[1] - c.t[0]
    assert np.all(a[[0, -1]] == 0.0)
    assert np.max(np.abs(a[:3])) < tol_mps2 and np.max(np.abs(a[-3:])) < tol_mps2
    v = integrate.cumulative_trapezoid(a, dx=dt, axis=0, initial=0.0)
    x = integrate.cumulative_trapezoid(v, dx=dt, axis=0, initial=0.0)
    scale = np.max(np.abs(c.displacement))
    # the conditioned acceleration integrates back to a displacement at rest at both ends (no drift left):
    # (trapezoids here): measured end velocity <= 1e-5 of the velocity's peak, end displacement <= 4e-5 of the
    # displacement's
    assert np.all(np.abs(v[-1]) < 2e-5 * np.max(np.abs(v), axis=0)) and np.all(np.abs(x[-1]) < 1e-4 * scale)
    assert np.all(c.displacement[[0, 1, -2, -1]] == 0.0)


def test_an_offset_is_removed_and_reported():
    t, a = _rings(1000.0)
    c = condition_reference(t, a + 0.05)
    _at_rest(c, 0.05)
    rep = c.report()["axes"]
    assert rep["x"]["offset_mps2"] == pytest.approx(0.05 + a[:, 0].mean(), abs=1e-12)
    # the offset alone drifts 0.05 t^2 / 2 (0.225 m in 3 s)
    assert rep["x"]["raw_drift_m"] == pytest.approx(0.05 * t[-1] ** 2 / 2 + integrate.trapezoid(
        integrate.cumulative_trapezoid(a[:, 0], t, initial=0.0), t), rel=1e-6)
    removed = (a + 0.05) - c.acc
    assert rep["y"]["removed_rms_mps2"] == pytest.approx(np.sqrt(np.mean(removed[:, 1] ** 2)))
    assert rep["y"]["removed_peak_mps2"] == pytest.approx(np.max(np.abs(removed[:, 1])))
    # the line a user reads gives each drift in the unit that reads best: 0.225 m of the offset in 3 s, and
    # 30 s of it as 22.5 m, not "+2.25e+04 mm"
    line = describe(c.report())
    assert "x: offset +0.05 m/s^2, trend " in line
    assert ", drift +225 mm (the raw record integrated twice) removed" in line
    t30 = np.arange(30000) / 1000.0
    long = 0.05 + 1e-3 * np.sin(2 * np.pi * 5 * t30)[:, None]  # an offset beside a little motion
    assert "drift +22.5 m (the raw record integrated twice) removed" in describe(condition_reference(t30, long).report())


def test_a_sensor_drift_in_the_acceleration_is_removed_and_reported():
    """A linear trend of the acceleration (an accelerometer's bias drifting 0.02 m/s^2 per s, on top of an offset)
    is no motion: the conditioned record is the one without it (measured: to 1e-12 of the rings' peak
    acceleration, the rings' own slope fitted out of both alike), and the report gives the trend. Left in (the
    offset removed alone), the high-pass's tails made it slow displacement at both ends: measured 139 / 70 um
    against the rings' 722 um here, ~200 um on a user's 5 s record."""
    t, a = _rings(1000.0)
    drift = 0.1 + 0.02 * (t - t.mean())[:, None] * np.array([1.0, -0.5])
    c, ref = condition_reference(t, a + drift), condition_reference(t, a)
    _at_rest(c, 0.05)
    rep = c.report()["axes"]
    assert rep["x"]["trend_mps2_per_s"] == pytest.approx(0.02 + ref.report()["axes"]["x"]["trend_mps2_per_s"],
                                                        abs=1e-12)
    assert rep["y"]["trend_mps2_per_s"] == pytest.approx(-0.01 + ref.report()["axes"]["y"]["trend_mps2_per_s"],
                                                        abs=1e-12)
    assert np.max(np.abs(c.acc - ref.acc)) < 1e-9 * np.max(np.abs(ref.acc))
    assert np.max(np.abs(c.displacement - ref.displacement)) < 1e-9 * np.max(np.abs(ref.displacement))


def test_a_displacement_drift_is_removed():
    """A constant 2 mm/s creep plus a slow 0.2 Hz sway in the displacement: gone after the 1 Hz high-pass,
    the rings kept."""
    t, a = _rings(2000.0)
    x_drift = 0.002 * t + 0.003 * np.sin(2 * np.pi * 0.2 * t)
    a_drift = np.gradient(np.gradient(x_drift, t), t)
    c = condition_reference(t, a + a_drift[:, None])
    _at_rest(c, 0.05)
    ref = condition_reference(t, a)
    # what is left of the drift in the conditioned record: measured 2.8 % of the rings' RMS
    err = np.sqrt(np.mean((c.acc - ref.acc) ** 2, axis=0)) / np.sqrt(np.mean(ref.acc ** 2, axis=0))
    assert np.all(err < 0.06)


def test_any_uniform_sample_rate_gives_the_same_record():
    """The same continuous record at 500 Hz and 2 kHz conditions to the same acceleration (compared at the
    500 Hz times): measured within 0.3 % of the peak."""
    t1, a1 = _rings(500.0)
    t2, a2 = _rings(2000.0)
    c1, c2 = condition_reference(t1, a1), condition_reference(t2, a2)
    for c in (c1, c2):
        _at_rest(c, 0.06)
    on_t1 = np.column_stack([np.interp(c1.t, c2.t, c2.acc[:, i]) for i in range(2)])
    assert np.max(np.abs(on_t1 - c1.acc)[5:-5]) < 0.006 * np.max(np.abs(c1.acc))
    assert c1.report()["sample_rate_hz"] == pytest.approx(500.0) and c2.report()["sample_rate_hz"] == pytest.approx(2000.0)


def test_pure_broadband_noise_keeps_its_band():
    """Band-limited white noise (flat to 150 Hz, as an accelerometer's front end passes it): its spectrum in
    3-150 Hz is kept."""
    rng = np.random.default_rng(1)
    fs = 1000.0
    a = signal.sosfilt(signal.butter(4, 150.0, fs=fs, output="sos"), rng.standard_normal(6000))[:, None]
    t = np.arange(len(a)) / fs
    c = condition_reference(t, a)
    _at_rest(c, 5.0)
    f, p_raw = signal.welch(a[:, 0], fs=fs, nperseg=2048)
    _, p_cond = signal.welch(c.acc[:, 0], fs=fs, nperseg=2048)
    band = (f > 3) & (f < 150)
    # Welch's windowed segments weigh the 0.2 s tapers little: measured 0.9999 of the power kept
    assert np.sum(p_cond[band]) / np.sum(p_raw[band]) == pytest.approx(1.0, abs=0.01)


@pytest.mark.parametrize("kw, match", [({"highpass_hz": 0.2}, "one period"), ({"taper_s": 1.0}, "quarter"),
                                       ({"highpass_hz": 600.0}, "Nyquist"), ({"taper_s": 0.0}, "taper"),
                                       ({"highpass_hz": 5.0}, "below 5 Hz: above, it cuts into the 5-15 Hz band"),
                                       ({"highpass_hz": 0.0}, "must be > 0"), ({"highpass_hz": -1.0}, "must be > 0")])
def test_bad_conditioning_parameters_are_refused(kw, match):
    t, a = _rings(1000.0)
    with pytest.raises(InputError, match=match):
        condition_reference(t, a, **kw)


@pytest.mark.parametrize("f_hz, band", [(1.5, 0), (4.0, 1), (10.0, 2), (22.0, 3), (60.0, 4)])
def test_a_sine_displacements_power_sits_in_its_own_band(f_hz, band):
    """A pure sine's power falls in the band holding its frequency (measured 1.0000 to four digits for each, the
    Hann window's leakage stays within 0.5 Hz bins of a band's inside; held at 0.99); the shares sum to 1."""
    fs = 2000.0
    t = np.arange(int(4 * fs)) / fs
    shares = band_shares(np.sin(2 * np.pi * f_hz * t), fs)
    assert shares[band] > 0.99 and sum(shares) == pytest.approx(1.0, abs=1e-12)


def test_the_report_splits_the_conditioned_displacement_by_band_up_to_the_records_nyquist():
    """Per axis the share of the conditioned displacement's power per band, the last band to the record's own
    Nyquist; the 6 / 9 Hz rings sit at 5-15 Hz (measured 0.992 / 1.000 at 500 Hz and 2 kHz alike; held at 0.98),
    and the line names the split."""
    for fs in (500.0, 2000.0):
        rep = condition_reference(*_rings(fs)).report()
        assert rep["displacement_bands_hz"] == [list(b) for b in displacement_bands_hz(fs)]
        assert rep["displacement_bands_hz"][-1] == [30.0, fs / 2]
        for r in rep["axes"].values():
            assert r["displacement_band_shares"][2] > 0.98 and sum(r["displacement_band_shares"]) == pytest.approx(1.0)
    assert "its power at 0-3/3-5/5-15/15-30/>30 Hz " in describe(rep)
    assert band_shares(np.zeros(100), fs) == [0.0] * 5  # a still axis has no power to split


def test_the_bands_stop_at_nyquist_and_a_signal_is_one_column():
    """At the slowest rate a record may have (60 Hz) the bands end at its 30 Hz Nyquist (no empty band past it);
    a 2-D array is refused rather than read along the wrong axis."""
    assert displacement_bands_hz(60.0) == [(0.0, 3.0), (3.0, 5.0), (5.0, 15.0), (15.0, 30.0)]
    assert displacement_bands_hz(1000.0)[-1] == (30.0, 500.0)
    t = np.arange(600) / 60.0
    assert band_shares(np.sin(2 * np.pi * 8 * t), 60.0)[2] > 0.99
    with pytest.raises(ValueError, match="1-D"):
        band_shares(np.sin(2 * np.pi * 8 * t)[:, None], 60.0)


def test_a_channel_that_is_an_offset_and_a_trend_alone_is_refused_as_still():
    """Conditioning removes an offset and a linear trend: a channel holding nothing else (a dead sensor's drift)
    would be still, and every error relative to it a division by zero. A ring beside it is kept."""
    t, a = _rings(1000.0)
    a[:, 1] = 0.1 + 0.02 * t
    with pytest.raises(InputError, match=r"acc_y_mps2 is an offset and a linear trend and nothing else"):
        condition_reference(t, a)
    a[:, 1] += 1e-4 * np.sin(2 * np.pi * 7 * t)  # a little motion on it: kept
    assert condition_reference(t, a).acc.shape == a.shape


def test_a_record_cut_mid_vibration_is_faded_in_and_out_and_gains_no_slow_motion():
    """18-40 Hz sines with a little 6 Hz, cut out of a longer vibration (not at zero at either end): integrated as
    cut, the record's jump at each end turns into slow displacement the high-pass keeps (measured: 1293 um of
    hand unit, 42 % of its power below 3 Hz, against the sines' own ~490 um); faded over 50 ms first, 537 um and
    1 %. A record already at rest at its ends is left as it was (measured: to 1e-7 of its RMS)."""
    t = np.arange(2500) / 1000.0
    acc = sum(a * np.sin(2 * np.pi * f * t + p) for a, f, p in ((3, 18, 0), (4, 25, 1), (3, 33, 2), (2, 40, 0.5)))
    acc = (acc + 0.1 * np.sin(2 * np.pi * 6 * t))[:, None]
    own = sum(a / (2 * np.pi * f) ** 2 for a, f in ((3, 18), (4, 25), (3, 33), (2, 40), (0.1, 6)))  # its peak bound
    faded, cut = condition_reference(t, acc), condition_reference(t, acc, fade_s=0.0)
    assert faded.report()["fade_s"] == 0.05
    assert np.abs(faded.displacement).max() < 1.2 * own < np.abs(cut.displacement).max()
    assert faded.report()["axes"]["x"]["displacement_band_shares"][0] < 0.03
    assert cut.report()["axes"]["x"]["displacement_band_shares"][0] > 0.3
    t, a = _rings(1000.0)
    still = condition_reference(t, a, fade_s=0.0).acc
    np.testing.assert_allclose(condition_reference(t, a).acc, still, atol=1e-4 * np.sqrt(np.mean(still ** 2)))
