"""Condition a measured acceleration record so that a testbed can play it from rest (thesis Appendix D).

A vehicle on the track drifts: the double integral of its hand-unit acceleration "keeps increasing", which a
testbed that shakes the hand unit in place cannot follow. Appendix D high-passes the record at 1 Hz; here
the record is turned into the displacement a testbed can play, and back:

1. the offset and a linear trend of the acceleration (a sensor's bias and its drift over the record; the
   least-squares line, through the record's mean at its middle) are removed: a sustained trend is no motion a
   hand unit on its cables makes, and left in, the high-pass's long tails would turn it into slow displacement
   at both ends;
2. the acceleration is faded in and out over ``fade_s`` (the same smoothstep): a record cut out of a longer one
   does not start or end at zero, and integrated as it is it would jump there, whose double integral is slow
   displacement the high-pass keeps;
3. the displacement is the double integral within the pass band
   (:func:`displacement_from_acceleration`: a zero-phase second-order Butterworth high-pass
   at ``highpass_hz`` on each integration, so neither an offset nor a drift survives);
4. the displacement is tapered to rest over ``taper_s`` at both ends (a smoothstep of zero slope and
   curvature at its ends) and is exactly zero on its first and last two samples;
5. the conditioned acceleration is its second derivative (in the frequency domain, exact in the band): it
   starts and ends at rest, with no mean and no net velocity, at the record's own sample rate (any uniform
   rate).

What was removed (raw minus conditioned) is reported per axis, with the drift the raw record implied.
"""
from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
from scipy import integrate, signal

from sysid.plant import InputError

#: Appendix D's high-pass: the testbed cannot follow the vehicle's net travel [Hz]
HIGHPASS_HZ = 1.0
#: a corner at or above this cuts into the 5-15 Hz band the magnets work in and a replay is judged on [Hz]
HIGHPASS_MAX_HZ = 5.0
#: a conditioned channel whose RMS is below this share of the raw one held an offset and a trend alone
STILL_SHARE = 1e-9
#: the acceleration's fade at each end before it is integrated [s]: measured on 18-40 Hz sines cut mid-vibration
#: (487 um of displacement), integrated as they were they conditioned to 1293 um with 42 % of the power below 3 Hz,
#: faded over 50 ms to 537 um and 1 %; a record at rest at its ends moves by about 1e-4 of its RMS
FADE_S = 0.05
#: taper of the displacement at each end [s]
TAPER_S = 0.2
#: edges of the bands a record's displacement power is split into [Hz], the last band up to Nyquist: below 3 Hz
#: an inertial actuator of ~11 mm stroke gives at most ~4 N (m (2 pi f)^2 S), from ~5 Hz it has authority, and
#: eq 5.1's impacts ring the FOUP at 10-25 Hz
DISPLACEMENT_BAND_EDGES_HZ = (0.0, 3.0, 5.0, 15.0, 30.0)


def highpass(x: np.ndarray, dt: float, f_hz: float = HIGHPASS_HZ) -> np.ndarray:
    """Zero-phase second-order Butterworth high-pass at ``f_hz`` [Hz] per column."""
    sos = signal.butter(2, f_hz, btype="highpass", fs=1.0 / dt, output="sos")
    return signal.sosfiltfilt(sos, x, axis=0)


def _second_derivative(x: np.ndarray, dt: float) -> np.ndarray:
    """``x''`` column-wise by FFT (zero-padded to twice the length), exact in the band at any sample rate and
    of zero mean; for an ``x`` at rest at both ends."""
    n = x.shape[0]
    pad = int(2 ** np.ceil(np.log2(2 * n)))
    w = 2 * np.pi * np.fft.rfftfreq(pad, dt)
    return np.fft.irfft(-(w ** 2)[:, None] * np.fft.rfft(x, n=pad, axis=0), n=pad, axis=0)[:n]


def displacement_from_acceleration(acc: np.ndarray, dt: float, highpass_hz: float = HIGHPASS_HZ) -> np.ndarray:
    """Displacement [m] whose second derivative is ``acc`` [m/s^2] within the pass band (Appendix D).

    Integrated in the frequency domain, ``X = -A / w^2``, with a zero-phase 2nd-order high-pass at
    ``highpass_hz`` (applied twice, once per integration) so that no DC or drift survives: the
    "designed displacement profile" of Figure D-1(a). Works column-wise.
    """
    a = np.asarray(acc, dtype=float)
    n = a.shape[0]
    pad = int(2 ** np.ceil(np.log2(2 * n)))
    w = 2 * np.pi * np.fft.rfftfreq(pad, dt)
    hp = (w / (2 * np.pi * highpass_hz)) ** 4 / (1 + (w / (2 * np.pi * highpass_hz)) ** 4)  # |butter2 hp|^2
    with np.errstate(divide="ignore", invalid="ignore"):
        gain = np.where(w > 0, -hp / w**2, 0.0)
    spec = np.fft.rfft(a - a.mean(axis=0), n=pad, axis=0)
    shape = (-1,) + (1,) * (a.ndim - 1)
    return np.fft.irfft(spec * gain.reshape(shape), n=pad, axis=0)[:n]


def displacement_bands_hz(fs_hz: float) -> list[tuple[float, float]]:
    """The bands of :data:`DISPLACEMENT_BAND_EDGES_HZ` below Nyquist at sample rate ``fs_hz`` [Hz]: (low, high)
    [Hz], the last up to Nyquist."""
    nyquist = 0.5 * fs_hz
    edges = [e for e in DISPLACEMENT_BAND_EDGES_HZ if e < nyquist] + [nyquist]
    return list(zip(edges[:-1], edges[1:]))


def band_shares(x: np.ndarray, fs_hz: float) -> list[float]:
    """Share of the power of ``x`` (1-D, sampled at ``fs_hz`` [Hz]) in each of :func:`displacement_bands_hz`
    (Welch, 0.5 Hz resolution, or the record's length if shorter); they sum to 1 (0 for a still ``x``)."""
    x = np.asarray(x, dtype=float)
    if x.ndim != 1:
        raise ValueError(f"band_shares takes one signal (1-D), got shape {x.shape}")
    f, p = signal.welch(x, fs=fs_hz, nperseg=min(len(x), int(2 * fs_hz)))
    total = float(np.sum(p))
    bands = displacement_bands_hz(fs_hz)
    last = len(bands) - 1
    return [float(np.sum(p[(f >= lo) & ((f < hi) | ((j == last) & (f <= hi)))]) / total) if total > 0 else 0.0
            for j, (lo, hi) in enumerate(bands)]


def second_difference(x: np.ndarray, dt: float) -> np.ndarray:
    """Acceleration [m/s^2] as the central second difference of ``x`` [m] per column; zero at both ends."""
    a = np.zeros_like(x)
    a[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2
    return a


@dataclass
class Conditioned:
    """A conditioned record: the acceleration [m/s^2] (n, axes) at the record's times, its displacement [m],
    and per axis what was removed (see :meth:`report`)."""

    t: np.ndarray
    acc: np.ndarray
    displacement: np.ndarray
    raw: np.ndarray
    highpass_hz: float
    taper_s: float
    axes: str
    fade_s: float
    removed: dict = field(default_factory=dict)

    def report(self) -> dict:
        """JSON-ready: the pass band and tapers, and per axis the offset [m/s^2] and trend [m/s^2 per s] removed,
        the raw record's drift (its plain double integral at the end: displacement [m] and velocity [m/s]), RMS and
        peak of the raw, the conditioned and the removed acceleration [m/s^2], the conditioned displacement's peak
        [m] and the share of its power in each of ``displacement_bands_hz`` [Hz] (:func:`band_shares`);
        ``sample_rate_hz`` [Hz]."""
        fs = 1.0 / float(self.t[1] - self.t[0])
        return {"highpass_hz": self.highpass_hz, "highpass": "2nd-order Butterworth, zero phase, on each "
                "integration", "taper_s": self.taper_s, "fade_s": self.fade_s, "sample_rate_hz": fs,
                "displacement_bands_hz": [list(b) for b in displacement_bands_hz(fs)], "axes": self.removed}


def condition_reference(t: np.ndarray, acc: np.ndarray, *, highpass_hz: float = HIGHPASS_HZ,
                        taper_s: float = TAPER_S, axes: str | None = None, detrend: bool = True,
                        fade_s: float = FADE_S) -> Conditioned:
    """Condition ``acc`` (``(n, axes)`` [m/s^2] at uniform times ``t`` [s]) as the module docstring says.

    Parameters
    ----------
    highpass_hz : float
        Corner of the high-pass [Hz] (Appendix D: 1 Hz); must leave at least one period in the record.
    taper_s : float
        Length of the taper at each end [s]; at most a quarter of the record.
    axes : str, optional
        Names of the columns (default ``"xy"[:n_axes]``), for the report.
    detrend : bool
        Remove the acceleration's linear trend with its offset (a measured record's sensor drift); False removes the
        offset alone, for a made signal whose slow trend is motion (the generator's vehicle acceleration).
    fade_s : float
        Length of the acceleration's fade at each end before it is integrated [s], 0 for none; a taper shorter
        than it shortens it to the taper.
    """
    t = np.asarray(t, dtype=float)
    a = np.asarray(acc, dtype=float)
    a = a.reshape(len(a), -1)
    if len(t) != len(a) or len(t) < 16:
        raise InputError(f"reference has {len(t)} times for {len(a)} samples; need the same number, >= 16")
    if not (np.all(np.isfinite(a)) and np.all(np.isfinite(t))):
        raise InputError("reference has non-finite samples")
    dt = float(t[1] - t[0])
    duration = len(t) * dt  # samples / rate, as the CSV reader counts a record's length
    if not (np.isfinite(highpass_hz) and highpass_hz > 0):
        raise InputError(f"high-pass corner {highpass_hz} Hz must be > 0 (the thesis' is 1 Hz; --no-condition "
                         f"learns the record as it is)")
    if not 1.0 / highpass_hz <= duration:
        raise InputError(f"high-pass corner {highpass_hz} Hz must leave one period ({1 / highpass_hz:g} s) "
                         f"within the {duration:g} s record")
    if not (np.isfinite(taper_s) and 0 < taper_s <= duration / 4):
        raise InputError(f"taper {taper_s} s must be in (0, {duration / 4:g}] (a quarter of the record)")
    if not (np.isfinite(fade_s) and fade_s >= 0):
        raise InputError(f"fade {fade_s} s must be >= 0")
    fade_s = min(fade_s, taper_s)
    if not highpass_hz < 0.5 / dt:
        raise InputError(f"high-pass corner {highpass_hz} Hz must be below Nyquist ({0.5 / dt:g} Hz)")
    if not highpass_hz < HIGHPASS_MAX_HZ:
        raise InputError(f"high-pass corner {highpass_hz} Hz must be below {HIGHPASS_MAX_HZ:g} Hz: above, it cuts "
                         f"into the 5-15 Hz band the magnets work in and a replay is judged on; the thesis' corner is 1 "
                         f"Hz")
    names = axes or "xy"[:a.shape[1]]
    offset = a.mean(axis=0)
    tc = t - t.mean()
    trend = tc @ (a - offset) / (tc @ tc) if detrend else np.zeros(a.shape[1])  # the least-squares slope [m/s^3]
    level = a - offset - np.outer(tc, trend)
    if fade_s > 0:
        level = level * taper_window(len(t), fade_s / dt)[:, None]
        # the fade leaves a little offset and trend of its own (measured: 8.8 % of the power below 3 Hz again on
        # the cut sines of FADE_S, 1.3 % with them removed)
        level -= level.mean(axis=0)
        if detrend:
            level -= np.outer(tc, tc @ level / (tc @ tc))
    x = displacement_from_acceleration(level, dt, highpass_hz)
    x *= taper_window(len(t), taper_s / dt)[:, None]
    # its second derivative in the frequency domain (a difference operator would cut the band near Nyquist);
    # the tapered displacement is smooth and at rest, so the ends are zero to rounding
    out = _second_derivative(x, dt)
    out[:2] = out[-2:] = 0.0
    for i, name in enumerate(names):
        # an offset and a linear trend alone (a dead channel's, or a still sensor's drift) leave nothing: every
        # error relative to that axis would then be a division by zero
        if not _rms(out[:, i]) > STILL_SHARE * max(_rms(a[:, i]), 1e-300):
            raise InputError(f"acc_{name}_mps2 is an offset and a linear trend and nothing else: conditioned, it is "
                             f"still (a dead channel?); leave the axis out if it carries nothing")
    # the raw record's drift: its plain double integral (nothing removed) at the end
    v_raw = integrate.cumulative_trapezoid(a, t, axis=0, initial=0.0)
    x_raw = integrate.cumulative_trapezoid(v_raw, t, axis=0, initial=0.0)
    removed = a - out
    rep = {}
    for i, name in enumerate(names):
        rep[name] = {"offset_mps2": float(offset[i]), "trend_mps2_per_s": float(trend[i]),
                     "raw_drift_m": float(x_raw[-1, i]), "raw_end_velocity_mps": float(v_raw[-1, i]),
                     "raw_rms_mps2": _rms(a[:, i]), "raw_peak_mps2": _peak(a[:, i]),
                     "conditioned_rms_mps2": _rms(out[:, i]), "conditioned_peak_mps2": _peak(out[:, i]),
                     "removed_rms_mps2": _rms(removed[:, i]), "removed_peak_mps2": _peak(removed[:, i]),
                     "displacement_peak_m": _peak(x[:, i]), "displacement_band_shares": band_shares(x[:, i], 1.0 / dt)}
    return Conditioned(t - t[0], out, x, a, float(highpass_hz), float(taper_s), names, float(fade_s), rep)


def taper_window(n: int, samples: float) -> np.ndarray:
    """0 on the first and last two samples, then a quintic smoothstep ``10 s^3 - 15 s^4 + 6 s^5`` up to 1 over
    ``samples``: what it tapers leaves rest with zero slope and zero curvature, so an acceleration starts and
    ends at zero without a step."""
    w = np.ones(n)
    m = max(int(round(samples)), 1)
    s = np.arange(m) / m
    ramp = s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)
    w[:2] = w[n - 2:] = 0.0
    w[2:2 + m] = ramp
    w[n - 2 - m:n - 2] = ramp[::-1]
    return w


def _rms(x: np.ndarray) -> float:
    return float(np.sqrt(np.mean(x ** 2)))


def _peak(x: np.ndarray) -> float:
    return float(np.max(np.abs(x)))


def _length(x_m: float) -> str:
    """``x_m`` [m] in the unit that reads best: m, mm or um."""
    for scale, unit in ((1.0, "m"), (1e-3, "mm")):
        if abs(x_m) >= scale:
            return f"{x_m / scale:+.3g} {unit}"
    return f"{x_m * 1e6:+.3g} um"


def band_labels(bands_hz) -> str:
    """``0-3/3-5/.../>30 Hz`` for bands (low, high) [Hz] whose last goes to Nyquist."""
    return "/".join([f"{lo:g}-{hi:g}" for lo, hi in bands_hz[:-1]] + [f">{bands_hz[-1][0]:g}"]) + " Hz"


def describe(report: dict) -> str:
    """Lines of a :meth:`Conditioned.report`: the band, then one indented line per axis with what was removed, the
    conditioned record's hand-unit displacement peak (the thesis' open-loop hand unit peaks at about 800 um: a
    record in the wrong unit shows here) and where its power sits."""
    bands = band_labels(report["displacement_bands_hz"])
    parts = [f"  {a}: offset {r['offset_mps2']:+.3g} m/s^2, trend {r['trend_mps2_per_s']:+.3g} m/s^2 per s, drift "
             f"{_length(r['raw_drift_m'])} (the raw record integrated twice) removed (removed RMS "
             f"{r['removed_rms_mps2']:.3g}, peak {r['removed_peak_mps2']:.3g} m/s^2 of raw RMS {r['raw_rms_mps2']:.3g}, peak {r['raw_peak_mps2']:.3g}); hand unit peak "
             f"{1e6 * r['displacement_peak_m']:.0f} um, its power at {bands} "
             + "/".join(f"{100 * v:.0f}" for v in r["displacement_band_shares"]) + " %"
             for a, r in report["axes"].items()]
    fade = f" (the acceleration faded over {1e3 * report['fade_s']:g} ms first)" if report.get("fade_s") else ""
    return "\n".join([f"conditioned: {report['highpass_hz']:g} Hz high-pass, {report['taper_s']:g} s tapers{fade} at "
                      f"{report['sample_rate_hz']:g} Hz"] + parts)

