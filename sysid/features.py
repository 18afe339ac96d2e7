"""Features of a frequency response: visible resonances / anti-resonances and shape errors."""
from __future__ import annotations

import numpy as np
from scipy.signal import find_peaks

#: a local extremum of |H| counts as visible when it stands out by this much [dB]
VISIBLE_PROMINENCE_DB = 0.1
#: prominence [dB] at which a measured response's resonances and anti-resonances count, and those of what it is
#: compared with: its noise has bumps of its own (1 % magnitude noise: bumps of 0.1 dB), the scenes' smallest
#: real feature stands out by 2.3 dB (`foup_x` at 3.1 / 3.7 Hz)
MEASURED_PROMINENCE_DB = 1.0


def magnitude_db(h: np.ndarray) -> np.ndarray:
    """20 log10 |h| [dB]."""
    return 20.0 * np.log10(np.abs(h))


def extrema(f_hz: np.ndarray, h: np.ndarray, prominence_db: float = VISIBLE_PROMINENCE_DB) -> dict[str, list[float]]:
    """Visible resonances (local maxima of |h|) and anti-resonances (local minima), in Hz.

    The peak frequency is refined by a parabola through the three grid points around it.
    """
    mag = magnitude_db(h)
    out = {}
    for key, sign in (("resonances_hz", 1.0), ("antiresonances_hz", -1.0)):
        idx, _ = find_peaks(sign * mag, prominence=prominence_db)
        freqs = []
        for i in idx:
            y0, y1, y2 = sign * mag[i - 1], sign * mag[i], sign * mag[i + 1]
            denom = y0 - 2 * y1 + y2
            shift = 0.5 * (y0 - y2) / denom if denom != 0 else 0.0
            freqs.append(float(f_hz[i] + shift * (f_hz[i + 1] - f_hz[i])))
        out[key] = freqs
    return out


def gain_normalization_db(h: np.ndarray, reference: np.ndarray) -> float:
    """The one gain [dB] that, added to ``h``, minimizes the RMS log-magnitude error to ``reference``."""
    return float(np.mean(magnitude_db(reference) - magnitude_db(h)))


def rms_db_error(h: np.ndarray, reference: np.ndarray) -> float:
    """RMS of the log-magnitude error [dB] after one gain normalization."""
    err = magnitude_db(h) - magnitude_db(reference) + gain_normalization_db(h, reference)
    return float(np.sqrt(np.mean(err**2)))


def match_extrema(found: list[float], target: list[float]) -> list[float]:
    """Relative frequency error of the nearest ``found`` extremum to each ``target`` one (inf if none)."""
    if not found:
        return [float("inf")] * len(target)
    f = np.asarray(found)
    return [float(np.min(np.abs(f - t)) / t) for t in target]
