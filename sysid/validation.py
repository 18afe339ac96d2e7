"""Time-domain validation of a fitted model (thesis Figures 3-4, 3-6, 3-8; eqs 3.9-3.10).

The plant and the fitted TF are driven by the same pre-designed excitation; the responses are overlaid and
compared by NRMSE and by the model's phase lead measured on the largest peak:
``omega = pi / (t2 - t1)`` from the model's largest peak ``t2`` and the opposite peak before it ``t1``
(eq 3.9), and ``lead = omega (t3 - t2)`` with ``t3`` the plant's matching peak (eq 3.10).
"""
from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy import signal

from sysid.linear_plant import LinearPlant
from sysid.plant import Plant, run_open_loop


def excitation_profile(duration_s: float, dt: float, peak: float, seed: int = 0,
                       band_hz: tuple[float, float] = (0.5, 20.0)) -> np.ndarray:
    """Seeded band-limited random signal with smooth start and end, scaled to ``peak`` (a force [N] or a
    coil current [A]): the "pre-designed" excitation of the thesis' model verification."""
    rng = np.random.default_rng(seed)
    n = int(round(duration_s / dt))
    sos = signal.butter(4, list(band_hz), btype="bandpass", fs=1.0 / dt, output="sos")
    f = signal.sosfiltfilt(sos, rng.standard_normal(n))
    f *= signal.windows.tukey(n, 0.2)
    return peak * f / np.max(np.abs(f))


def nrmse(y: np.ndarray, ref: np.ndarray) -> float:
    """RMS error normalized by the RMS of the reference."""
    return float(np.sqrt(np.mean((y - ref) ** 2)) / np.sqrt(np.mean(ref**2)))


def band_nrmse(y: np.ndarray, ref: np.ndarray, dt: float, band_hz: tuple[float, float] = (1.0, 30.0)) -> float:
    """NRMSE of ``y`` against ``ref`` after the same zero-phase band-pass (4th-order Butterworth) on both."""
    sos = signal.butter(4, list(band_hz), btype="bandpass", fs=1.0 / dt, output="sos")
    return nrmse(signal.sosfiltfilt(sos, y, axis=0), signal.sosfiltfilt(sos, ref, axis=0))


def peak_error(y: np.ndarray, ref: np.ndarray) -> float:
    """Relative error of the largest absolute value: ``max|y| / max|ref| - 1``."""
    return float(np.max(np.abs(y)) / np.max(np.abs(ref)) - 1.0)


def peak_lead(t: np.ndarray, model: np.ndarray, measured: np.ndarray) -> dict:
    """The model's phase lead on its largest peak, eqs 3.9-3.10.

    ``t2`` is the model's largest extremum that has an opposite extremum before it (``t1``) and a
    measured extremum of the same sign within half a period (``t3``). Returns ``t1_s``, ``t2_s``,
    ``t3_s``, ``omega_rad_s`` and ``lead_deg`` (positive: the model peaks first, as the thesis' models do
    against the friction-lagged testbed).
    """
    maxima, _ = signal.find_peaks(model)
    minima, _ = signal.find_peaks(-model)
    ext = np.sort(np.concatenate([maxima, minima]))
    is_max = np.isin(ext, maxima)
    meas = {True: signal.find_peaks(measured)[0], False: signal.find_peaks(-measured)[0]}
    for j in np.argsort(-np.abs(model[ext])):
        i2, sign = int(ext[j]), bool(is_max[j])
        before = ext[:j][is_max[:j] != sign]
        if len(before) == 0:
            continue
        i1 = int(before[-1])
        near = meas[sign][np.abs(meas[sign] - i2) <= (i2 - i1)]
        if len(near) == 0:
            continue
        i3 = int(near[np.argmin(np.abs(near - i2))])
        omega = np.pi / (t[i2] - t[i1])
        return {"t1_s": float(t[i1]), "t2_s": float(t[i2]), "t3_s": float(t[i3]), "omega_rad_s": float(omega),
                "lead_deg": float(np.degrees(omega * (t[i3] - t[i2])))}
    raise ValueError("no model peak with an opposite peak before it and a measured peak near it")


@dataclass
class Validation:
    t: np.ndarray
    current_a: np.ndarray
    plant: np.ndarray
    model: np.ndarray
    nrmse: float
    lead: dict


def validate(plant: Plant, model_tf, current_a: np.ndarray, *, input: str, output: str) -> Validation:
    """Drive ``plant`` and the fitted ``model_tf`` (python-control, output/input) with the same current.

    Both start at rest; the plant's output is taken relative to its first reading (an encoder reads from
    its own zero).
    """
    y_plant = run_open_loop(plant, current_a, [input], [output])[:, 0]
    y_plant = y_plant - y_plant[0]
    y_model = run_open_loop(LinearPlant(model_tf, plant.dt, [input], [output]), current_a, [input], [output])[:, 0]
    t = np.arange(len(current_a)) * plant.dt
    return Validation(t, np.asarray(current_a), y_plant, y_model, nrmse(y_model, y_plant), peak_lead(t, y_model, y_plant))
