"""Synthetic OHT hand-unit acceleration references, and the displacement a testbed can reproduce.

The fab's recording (thesis Figure 3-10) is proprietary. :func:`oht_reference` builds a seeded stand-in
with what that recording shows: quiet until the vehicle starts to speed up, a first large peak near
0.3 s as the hoisted hand unit is jerked into motion and swings on its belts, track-joint impacts that
ring the hand unit's structural modes, and broadband running vibration growing with speed. As Appendix D
explains, a testbed shakes the hand unit in place, so the profile is high-passed at 1 Hz (the vehicle's
net travel removed); its displacement is then tapered to rest over the first and last 0.25 s, so that
the acceleration is the exact second difference of a displacement a testbed can play from rest and end
at rest (zero mean, zero net velocity).
"""
from __future__ import annotations

import numpy as np
from scipy import signal

from sysid.plant import InputError

#: Appendix D's high-pass: the testbed cannot follow the vehicle's net travel [Hz]
HIGHPASS_HZ = 1.0
#: open-loop peaks the thesis' experiments see (sections 4.2-4.3): hand-unit displacement [m]
HAND_UNIT_PEAK_M = 800e-6


def _highpass(x: np.ndarray, dt: float, f_hz: float = HIGHPASS_HZ) -> np.ndarray:
    sos = signal.butter(2, f_hz, btype="highpass", fs=1.0 / dt, output="sos")
    return signal.sosfiltfilt(sos, x, axis=0)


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


def _ringing(t: np.ndarray, t0: float, freqs, zetas, amps, phases) -> np.ndarray:
    """Sum of damped sinusoids starting at ``t0`` (a track-joint impact ringing the structure)."""
    tau = np.clip(t - t0, 0.0, None)
    out = np.zeros_like(t)
    on = t >= t0
    for f, z, a, p in zip(freqs, zetas, amps, phases):
        w = 2 * np.pi * f
        out[on] += a * np.exp(-z * w * tau[on]) * np.sin(w * np.sqrt(1 - z * z) * tau[on] + p)
    return out


def oht_reference(seed: int = 0, *, duration_s: float = 4.0, fs_hz: float = 1000.0, axes: str = "xy",
                  hand_unit_peak_m: float = HAND_UNIT_PEAK_M, y_to_x: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    """Seeded synthetic hand-unit acceleration of an OHT vehicle starting and running over track joints.

    Parameters
    ----------
    seed : int
        Same seed, same profile.
    duration_s : float
        Length [s] (>= 1.5).
    fs_hz : float
        Sample rate [Hz].
    axes : {"x", "xy"}
        X = travel direction; Y = lateral.
    hand_unit_peak_m : float
        Scale: peak of the X displacement the profile implies (:func:`displacement_from_acceleration`);
        the thesis' open-loop hand unit moves ~800 um.
    y_to_x : float
        Y displacement peak relative to X.

    Returns
    -------
    t : ndarray
        Time [s], from 0.
    acc : ndarray
        ``(n, len(axes))`` acceleration [m/s^2], zero mean, high-passed at 1 Hz.
    """
    if axes not in ("x", "xy"):
        raise InputError(f"axes {axes!r} must be x or xy")
    if not duration_s >= 1.5 or not fs_hz >= 200:
        raise InputError(f"reference duration {duration_s} s must be >= 1.5 and fs {fs_hz} Hz >= 200")
    rng = np.random.default_rng(seed)
    dt = 1.0 / fs_hz
    t = np.arange(int(round(duration_s * fs_hz))) * dt
    t_start = 0.3 + rng.uniform(-0.03, 0.03)
    # vehicle speeds up: jerk-limited ramp of its acceleration (rise ~0.25 s), held, then eased
    a_vehicle = rng.uniform(1.5, 2.5) * np.clip((t - t_start + 0.25) / 0.25, 0, 1) ** 2
    speed = np.cumsum(a_vehicle) * dt
    # track joints: spacing in metres passed at the current speed -> impact times
    distance = np.cumsum(speed) * dt
    marks = np.cumsum(rng.uniform(0.25, 0.45, 64)) - 0.2  # joint positions along the track [m]
    joints = t[np.searchsorted(distance, marks[marks < distance[-1]])]
    out = []
    for axis in axes:
        # the hand unit swings on its hoist belts (2-4 Hz) when the vehicle jerks it into motion
        f_sw, z_sw = rng.uniform(2.2, 3.8), rng.uniform(0.04, 0.1)
        sway = signal.lti([(2 * np.pi * f_sw) ** 2], [1, 2 * z_sw * 2 * np.pi * f_sw, (2 * np.pi * f_sw) ** 2])
        _, resp, _ = signal.lsim(sway, a_vehicle, t)
        a = resp * (1.0 if axis == "x" else rng.uniform(0.15, 0.3))
        for tj in joints:
            n_modes = 3
            a += _ringing(t, tj, rng.uniform(6.0, 28.0, n_modes), rng.uniform(0.03, 0.08, n_modes),
                          rng.normal(0, 3.0, n_modes) * (1.0 if axis == "x" else 0.8),
                          rng.uniform(0, 2 * np.pi, n_modes))
        sos = signal.butter(4, [3.0, 40.0], btype="bandpass", fs=fs_hz, output="sos")
        running = signal.sosfiltfilt(sos, rng.standard_normal(len(t))) * np.clip(speed / max(speed.max(), 1e-9), 0, 1)
        a += 0.5 * running / np.std(running)
        out.append(a)
    acc = _highpass(np.column_stack(out), dt)
    # what a testbed can play from rest: the displacement (Appendix D's design) tapered to rest over the
    # first and last 0.25 s, and the acceleration its exact second difference (zero mean by construction)
    x = displacement_from_acceleration(acc, dt)
    x *= signal.windows.tukey(len(t), min(1.0, 0.5 / duration_s))[:, None]
    x *= (np.array([1.0, y_to_x])[:len(axes)] * hand_unit_peak_m / np.max(np.abs(x), axis=0))
    acc = np.zeros_like(x)
    acc[1:-1] = (x[2:] - 2 * x[1:-1] + x[:-2]) / dt**2
    return t, acc
