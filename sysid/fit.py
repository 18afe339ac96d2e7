"""Rational transfer-function fit to a measured frequency response (thesis sections 3.2.1-3.2.2).

As the thesis does it: ``scipy.optimize.least_squares(method="trf")`` on the log magnitude, every complex
pair written ``s^2 + 2 a s + wP^2 + 2 a^2`` -- ``wP`` is then exactly the frequency of the pair's own peak
(or dip), bounded to +-2 Hz around the peak the data shows, and ``a = zeta wn >= 0``. The model order comes
from the lumped structure: eq 3.2 (hand unit: 1 zero pair, 2 pole pairs) or eq 3.11 (with FOUP: 2 zero
pairs, 3 pole pairs). And better: pairs whose feature the data does not show (the multi-axis FOUP scene
damps one away) get the whole band instead of a +-2 Hz box, several damping starts are tried and the best
kept, and the phase the magnitude-only fit implies is compared with the measured one: the extra lag is
the bearing friction the thesis reports (15 deg, 8 deg).
"""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np
from scipy.optimize import least_squares
from scipy.signal import find_peaks

from sysid.plant import InputError

#: the fewest frequencies a fit takes (more than any structure's free parameters)
FIT_MIN_POINTS = 8
#: (zero pairs, pole pairs) of the lumped model's X1/F
STRUCTURES = {"3.2": (1, 2), "3.11": (2, 3)}
#: the thesis' box around a detected peak [Hz]
PEAK_BOUND_HZ = 2.0
_A_STARTS = (0.02, 0.08, 0.3)  # starting a / wP


@dataclass
class FitResult:
    """``H(s) = gain * prod(zero pairs) / prod(pole pairs)``; each pair ``(a, wP)`` [rad/s]."""

    gain: float
    zero_pairs: np.ndarray  # (nz, 2): a, wP
    pole_pairs: np.ndarray  # (np, 2)
    structure: str
    rms_db: float

    @staticmethod
    def _quad(a: float, wp: float) -> np.ndarray:
        return np.array([1.0, 2 * a, wp**2 + 2 * a**2])

    @property
    def zero_factors(self) -> list[np.ndarray]:
        """``[1, c1, c0]`` of each zero pair ``s^2 + c1 s + c0``, by natural frequency."""
        return [self._quad(a, w) for a, w in self.zero_pairs]

    @property
    def pole_factors(self) -> list[np.ndarray]:
        return [self._quad(a, w) for a, w in self.pole_pairs]

    @property
    def num(self) -> np.ndarray:
        """Numerator, highest power first."""
        out = np.array([self.gain])
        for q in self.zero_factors:
            out = np.polymul(out, q)
        return out

    @property
    def den(self) -> np.ndarray:
        """Monic denominator, highest power first."""
        out = np.array([1.0])
        for q in self.pole_factors:
            out = np.polymul(out, q)
        return out

    @property
    def poles_hz(self) -> list[float]:
        """Natural frequency ``|s| / 2 pi`` of each pole pair [Hz]."""
        return [float(np.sqrt(w**2 + 2 * a**2) / (2 * np.pi)) for a, w in self.pole_pairs]

    @property
    def zeros_hz(self) -> list[float]:
        return [float(np.sqrt(w**2 + 2 * a**2) / (2 * np.pi)) for a, w in self.zero_pairs]

    def response(self, f_hz: np.ndarray) -> np.ndarray:
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        return np.polyval(self.num, s) / np.polyval(self.den, s)

    def tf(self):
        return control.tf(self.num, self.den)


def _features(f_hz: np.ndarray, mag_db: np.ndarray, sign: float) -> list[tuple[float, float]]:
    """(frequency [Hz], prominence [dB]) of the peaks (sign +1) or dips (-1), most prominent first."""
    idx, props = find_peaks(sign * mag_db, prominence=0.1)
    order = np.argsort(props["prominences"])[::-1]
    return [(float(f_hz[idx[i]]), float(props["prominences"][i])) for i in order]


def _log_model(p: np.ndarray, s: np.ndarray, nz: int, npole: int) -> np.ndarray:
    out = np.full(s.shape, p[0])
    for i in range(nz + npole):
        a, w = p[1 + 2 * i], p[2 + 2 * i]
        q = np.log10(np.abs(s**2 + 2 * a * s + w**2 + 2 * a**2))
        out = out + (q if i < nz else -q)
    return out


def fit_structure(structure) -> tuple[int, int, str]:
    """``(zero pairs, pole pairs, name)`` of a fit structure: a thesis equation's (:data:`STRUCTURES`: ``"3.2"``,
    ``"3.11"``) or any ``(zero_pairs, pole_pairs)`` with ``0 <= zero_pairs <= pole_pairs`` (named ``"1/2"``);
    :class:`InputError` otherwise."""
    if isinstance(structure, str):
        if structure not in STRUCTURES:
            raise InputError(f"unknown fit structure {structure!r}; use one of {', '.join(STRUCTURES)} (the thesis' "
                             f"equations) or a (zero_pairs, pole_pairs) pair")
        return (*STRUCTURES[structure], structure)
    try:
        nz, npole = structure
    except (TypeError, ValueError):
        raise InputError(f"fit structure {structure!r} must be a thesis equation or (zero_pairs, pole_pairs)") from None
    if not all(isinstance(v, (int, np.integer)) and not isinstance(v, bool) for v in (nz, npole)):
        raise InputError(f"fit structure {structure!r}: zero and pole pair counts must be whole numbers")
    nz, npole = int(nz), int(npole)
    if not 0 <= nz <= npole or npole < 1:
        raise InputError(f"fit structure ({nz}, {npole}) needs 0 <= zero pairs <= pole pairs and >= 1 pole pair")
    return nz, npole, f"{nz}/{npole}"


def fit_transfer_function(f_hz: np.ndarray, response: np.ndarray, structure="3.2") -> FitResult:
    """Fit a TF of complex pole and zero pairs to a measured response (log-magnitude least squares, TRF).

    Parameters
    ----------
    f_hz : ndarray
        Frequencies [Hz], distinct (taken in increasing order).
    response : ndarray
        Complex (or magnitude) response; only ``|response|`` is fitted.
    structure : {"3.2", "3.11"} or (int, int)
        The lumped model whose order is used (eq 3.2: 1 zero pair over 2 pole pairs, the hand unit; eq 3.11: 2
        over 3, with the FOUP), or any ``(zero_pairs, pole_pairs)`` of a plant of your own. Only complex pairs:
        no real poles, integrators or zeros at the origin (a velocity or acceleration output fits badly:
        ``rms_db`` says how badly).
    """
    nz, npole, name = fit_structure(structure)
    f = np.asarray(f_hz, dtype=float).ravel()
    mag = np.abs(np.asarray(response)).ravel()
    need = max(FIT_MIN_POINTS, 2 * (nz + npole) + 2)
    if f.size < need or mag.size != f.size:
        raise InputError(f"fit needs >= {need} response points at as many frequencies, got {mag.size} at {f.size}")
    bad = ~np.isfinite(mag) | (mag <= 0) | ~np.isfinite(f) | (f <= 0)
    if bad.any():
        raise InputError(f"fit needs finite, non-zero response points at frequencies > 0: {int(bad.sum())} of "
                         f"{f.size} are not (first at {f[bad][0]:g} Hz)")
    order = np.argsort(f)
    f, mag = f[order], mag[order]
    if np.any(np.diff(f) <= 0):
        raise InputError(f"fit frequencies must be distinct: {f[1:][np.diff(f) <= 0][0]:g} Hz appears twice")
    s = 2j * np.pi * f
    y = np.log10(mag)
    w_lo, w_hi = 2 * np.pi * f[0], 2 * np.pi * f[-1]
    mag_db = 20 * y

    def boxes(feats, n):
        out = []
        for fk, _ in feats[:n]:
            w = 2 * np.pi * fk
            out.append((w, max(w - 2 * np.pi * PEAK_BOUND_HZ, 0.2 * w_lo), w + 2 * np.pi * PEAK_BOUND_HZ))
        out.sort()
        missing = n - len(out)
        # a pair the data does not show: anywhere in the band, started between the shown features
        starts = np.geomspace(w_lo * 1.5, w_hi / 1.5, missing + 2)[1:-1] if missing else []
        out += [(w, 0.5 * w_lo, 2.0 * w_hi) for w in starts]
        return out

    zb = boxes(_features(f, mag_db, -1.0), nz)
    pb = boxes(_features(f, mag_db, +1.0), npole)
    lo, hi = [-np.inf], [np.inf]
    for _, wl, wh in zb + pb:
        lo += [0.0, wl]
        hi += [np.inf, wh]
    best = None
    for a_frac in _A_STARTS:
        p0 = [0.0]
        for w, _, _ in zb + pb:
            p0 += [a_frac * w, w]
        p0 = np.clip(p0, np.array(lo) + 1e-12, np.array(hi) - 1e-12)
        p0[0] = np.mean(y - _log_model(p0, s, nz, npole) + p0[0])
        res = least_squares(lambda p: _log_model(p, s, nz, npole) - y, p0, bounds=(lo, hi), method="trf",
                            x_scale="jac", xtol=1e-12, ftol=1e-12, gtol=1e-12, max_nfev=4000)
        if best is None or res.cost < best.cost:
            best = res
    p = best.x
    pairs = p[1:].reshape(-1, 2)
    natural = np.hypot(pairs[:, 1], np.sqrt(2.0) * pairs[:, 0])  # |s| of each pair: the order poles_hz reports
    zeros = pairs[:nz][np.argsort(natural[:nz])]
    poles = pairs[nz:][np.argsort(natural[nz:])]
    rms = float(np.sqrt(np.mean((20 * (_log_model(p, s, nz, npole) - y)) ** 2)))
    return FitResult(float(10 ** p[0]), zeros, poles, name, rms)


def phase_lag_deg(f_hz: np.ndarray, measured: np.ndarray, fit: FitResult) -> dict:
    """Extra phase lag of the measurement behind the fitted (minimum-phase) model [deg].

    Returns the median over the grid (the thesis' single "additional lag") and the 10th/90th percentiles.
    Positive: the measurement lags, as bearing friction makes it.
    """
    lag = np.degrees(np.angle(fit.response(f_hz) / np.asarray(measured)))
    return {"phase_lag_deg": float(np.median(lag)),
            "phase_lag_deg_p10_p90": [float(np.percentile(lag, 10)), float(np.percentile(lag, 90))]}
