"""Synthetic OHT hand-unit acceleration references of several kinds (:data:`KINDS`, :func:`oht_reference`).

The fab's recording (thesis Figure 3-10) is proprietary; each kind is a seeded stand-in built from what the
thesis says of it, and none is shaped to suit a controller. Every kind is returned as a testbed can play it
(Appendix D): high-passed at 1 Hz, its displacement at rest at both ends, scaled to a hand-unit displacement
peak.

``joint-rings`` (:func:`joint_rings_reference`):  a gradual start as the vehicle speeds up and a first peak near 0.3 s
(Appendix D), then "mostly impact-type vibrations" with "no dominant frequency" (sections 4.1-4.2): each
track joint the vehicle rolls over rings the hoisted hand unit's suspension modes (7-14 Hz, where the
testbed's hand unit has its own: 10.8 Hz in eq 3.8, 9 Hz in eq 3.12) and its structure (15-40 Hz), over a broadband running floor and a small start-up sway on the hoist belts (2-4 Hz).

Why the displacement sits at 7-14 Hz: the open-loop peaks the thesis suppresses (~800 um of hand unit
with FOUP accelerations of several m/s^2, Table 4.2, Figures 4-9 to 4-12) are only consistent with motion
near 10 Hz (800 um at 3 Hz is 0.3 m/s^2), and only there can the inertial actuator act at all: cancelling
800 um takes ~12-16 N and 3-6 mm of stroke at 8-12 Hz on the twin, but 25 N and 70 mm at 3 Hz
(m (2 pi f)^2 x_stroke is 4 N at 3 Hz). A reference dominated by low-frequency sway would measure the
actuator's stroke, not the controller. (Those are arguments for this kind, which puts most of its
displacement where the actuator can act; the ``broadband`` kind below does not.)

``broadband`` (:func:`broadband_reference`): the thesis' own description of the record (section 4.1): it
"does not exhibit any dominant frequency components and instead spans the entire frequency range", and each
run is "distinct due to the different initial conditions and the different disturbance sources such as gaps
on the track and motion changes". A vehicle starts from rest, changes speed a few times and may stop and
start again; the hand unit sees the vehicle's acceleration (motion changes), a short broadband impact at
each gap of an irregular track (its level following the speed), and running roughness, broadband and
speed-dependent; no mode of any structure is put in. The record is conditioned like a measured one
(:func:`sysid.conditioning.condition_reference`) and scaled to the hand-unit displacement peak.

As Appendix D explains (joint rings), a testbed shakes the hand unit in place, so the profile is high-passed at 1 Hz
(the vehicle's net travel removed); its displacement is then tapered to rest over the first and last
0.25 s, so that the acceleration is the exact second difference of a displacement a testbed can play
from rest and end at rest (zero mean, zero net velocity).
"""
from __future__ import annotations

import numpy as np
from scipy import signal

from sysid.conditioning import condition_reference, displacement_from_acceleration, highpass, second_difference
from sysid.plant import InputError

#: open-loop peaks the thesis' experiments see (sections 4.2-4.3): hand-unit displacement [m]
HAND_UNIT_PEAK_M = 800e-6


def _ring(t: np.ndarray, t0: float, f_hz: float, zeta: float, pulse_s: float) -> np.ndarray:
    """Displacement of one mode rung by a track joint, unit peak.

    The mode ``1 / (s^2 + 2 zeta w s + w^2)`` driven by one full sine cycle of base acceleration lasting
    ``pulse_s`` (the wheel over the joint: up and down again, no net velocity), from rest at ``t0``: it
    starts at rest and dies out at rest, with no DC content.
    """
    dt = t[1] - t[0]
    i0 = int(round(t0 / dt))
    tau = t[i0:] - t[i0]
    pulse = np.where(tau < pulse_s, np.sin(2 * np.pi * tau / pulse_s), 0.0)
    w = 2 * np.pi * f_hz
    b, a = signal.bilinear([-1.0], [1.0, 2 * zeta * w, w * w], fs=1.0 / dt)
    x = np.zeros_like(t)
    x[i0:] = signal.lfilter(b, a, pulse)
    peak = np.max(np.abs(x))
    return x / peak if peak > 0 else x  # a joint on the last samples has not rung yet


def _check(duration_s: float, fs_hz: float, axes: str, hand_unit_peak_m: float, y_to_x: float) -> None:
    if axes not in ("x", "xy"):
        raise InputError(f"axes {axes!r} must be x or xy")
    if not (np.isfinite(hand_unit_peak_m) and hand_unit_peak_m > 0):
        raise InputError(f"reference hand-unit peak {1e6 * hand_unit_peak_m:g} um must be > 0")
    if not (np.isfinite(y_to_x) and y_to_x > 0):
        raise InputError(f"reference Y/X peak ratio {y_to_x} must be > 0")
    if not duration_s >= 1.5:
        raise InputError(f"reference duration {duration_s} s must be >= 1.5 s")
    if not fs_hz >= 200:
        raise InputError(f"reference sample rate {fs_hz} Hz must be >= 200 Hz (its content reaches ~100 Hz)")


def joint_rings_reference(seed: int = 0, *, duration_s: float = 4.0, fs_hz: float = 1000.0, axes: str = "xy",
                          hand_unit_peak_m: float = HAND_UNIT_PEAK_M,
                          y_to_x: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    """Seeded synthetic hand-unit acceleration of an OHT vehicle starting and running over track joints.

    Parameters
    ----------
    seed : int
        Same seed, duration and rate: same profile. The noise is drawn sample by sample, X's before Y's, so
        another rate or length gives another Y (and another noise on X).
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
    _check(duration_s, fs_hz, axes, hand_unit_peak_m, y_to_x)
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
    # the jerk at the end of the start-up ramp rings the hand unit too: the first (and largest) peak
    joints = np.concatenate([[t_start], joints[joints > t_start + 0.05]])
    running_band = signal.butter(4, [3.0, 40.0], btype="bandpass", fs=fs_hz, output="sos")
    out = []
    for axis in axes:
        # displacement levels relative to the first peak: sway on the hoist belts 15 %, each joint rings a
        # suspension mode (20-80 %) and a structural one (1-3 %), running floor 1 %
        f_sw, z_sw = rng.uniform(2.2, 3.8), rng.uniform(0.04, 0.1)
        w_sw = 2 * np.pi * f_sw
        _, x_sway, _ = signal.lsim(signal.lti([-1.0], [1, 2 * z_sw * w_sw, w_sw**2]), a_vehicle, t)
        x_sway = highpass(x_sway, dt)
        x = 0.15 * x_sway / np.max(np.abs(x_sway))
        for k, tj in enumerate(joints):
            for lo, hi, level in ((7.0, 14.0, 1.0 if k == 0 else rng.uniform(0.2, 0.8)),
                                  (15.0, 40.0, rng.uniform(0.01, 0.03))):
                f_m, z_m = np.exp(rng.uniform(np.log(lo), np.log(hi))), rng.uniform(0.05, 0.15)
                x += rng.choice([-1.0, 1.0]) * level * _ring(t, tj, f_m, z_m, rng.uniform(0.5, 1.0) / f_m)
        running = signal.sosfiltfilt(running_band, rng.standard_normal(len(t))) * np.clip(speed / max(speed.max(), 1e-9), 0, 1)
        x_run = displacement_from_acceleration(running, dt)
        x += 0.01 * x_run / np.max(np.abs(x_run))
        out.append(x)
    # Appendix D: the displacement high-passed at 1 Hz, then tapered to rest over the first and last
    # 0.25 s; the acceleration is its exact second difference (zero mean, zero net velocity)
    x = highpass(np.column_stack(out), dt)
    x *= signal.windows.tukey(len(t), min(1.0, 0.5 / duration_s))[:, None]
    x *= (np.array([1.0, y_to_x])[:len(axes)] * hand_unit_peak_m / np.max(np.abs(x), axis=0))
    x[:2] = x[-2:] = 0.0  # at rest at both ends: the second difference then sums to exactly zero
    acc = second_difference(x, dt)
    return t, acc


def _smooth_step(t: np.ndarray, t0: float, rise_s: float) -> np.ndarray:
    """0 before ``t0``, 1 after ``t0 + rise_s``, a smoothstep between (a jerk-limited change)."""
    s = np.clip((t - t0) / rise_s, 0.0, 1.0)
    return s ** 3 * (10.0 - 15.0 * s + 6.0 * s * s)


def _vehicle_acceleration(t: np.ndarray, rng: np.random.Generator) -> np.ndarray:
    """Acceleration [m/s^2] of a vehicle that starts from rest, changes speed a few times and may stop and
    start again within the record; each change jerk-limited (rises of 50-150 ms)."""
    duration = t[-1]
    a = np.zeros_like(t)
    speed, now = 0.0, rng.uniform(0.1, 0.4)
    stop_at = rng.uniform(0.45, 0.7) * duration if rng.random() < 0.4 else np.inf
    while now < duration:
        if speed == 0.0:
            target = rng.uniform(1.0, 3.0)  # start (or restart) [m/s]
        elif now >= stop_at:
            target, stop_at = 0.0, np.inf  # a stop
        else:
            target = float(np.clip(speed + rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 1.2), 0.5, 3.5))
        accel = rng.uniform(0.8, 2.5) * np.sign(target - speed)
        hold = abs(target - speed) / abs(accel) if accel else 0.0
        rise = rng.uniform(0.05, 0.15)
        a += accel * (_smooth_step(t, now, rise) - _smooth_step(t, now + hold, rise))
        speed = target
        now += hold + rise + rng.uniform(0.2, 1.0) * (0.3 if target == 0.0 else 1.0)
    return a


def broadband_reference(seed: int = 0, *, duration_s: float = 4.0, fs_hz: float = 1000.0, axes: str = "xy",
                        hand_unit_peak_m: float = HAND_UNIT_PEAK_M,
                        y_to_x: float = 0.6) -> tuple[np.ndarray, np.ndarray]:
    """Seeded recording-like hand-unit acceleration: motion changes, track gaps and roughness, no mode put in.

    Parameters and returns as :func:`joint_rings_reference`. X (travel) carries the vehicle's acceleration,
    the gaps' impacts and roughness; Y (lateral) the same gaps (another level and sign each) and its own
    roughness. Each component's level is drawn per run (0.5-1.5 of a common scale by RMS); the impacts
    are half-sine pulses of 3-15 ms (broadband to ~100 Hz), the roughness white in 1-80 Hz, both scaled by
    the speed.
    """
    _check(duration_s, fs_hz, axes, hand_unit_peak_m, y_to_x)
    rng = np.random.default_rng(seed)
    dt = 1.0 / fs_hz
    t = np.arange(int(round(duration_s * fs_hz))) * dt
    a_vehicle = _vehicle_acceleration(t, rng)
    speed = np.cumsum(a_vehicle) * dt
    v_rel = np.clip(speed / max(speed.max(), 1e-9), 0.0, None)
    distance = np.cumsum(speed) * dt
    gaps = np.cumsum(rng.uniform(0.15, 1.5, 256))  # an irregular track [m]
    hits = np.searchsorted(distance, gaps[gaps < distance[-1]])
    band = signal.butter(4, [1.0, 80.0], btype="bandpass", fs=fs_hz, output="sos")

    def unit(x: np.ndarray) -> np.ndarray:
        rms = np.sqrt(np.mean(x ** 2))
        return x / rms if rms > 0 else x

    out = []
    for axis in axes:
        impacts = np.zeros_like(t)
        for k in hits:
            width = rng.uniform(0.003, 0.015)
            tau = t - t[k]
            pulse = np.where((tau >= 0) & (tau < width), np.sin(np.pi * np.clip(tau, 0, None) / width), 0.0)
            impacts += rng.choice([-1.0, 1.0]) * rng.uniform(0.3, 1.0) * v_rel[k] * pulse
        rough = signal.sosfilt(band, rng.standard_normal(len(t))) * v_rel
        parts = [unit(impacts), unit(rough)] + ([unit(a_vehicle)] if axis == "x" else [])
        out.append(sum(rng.uniform(0.5, 1.5) * p for p in parts))
    # the vehicle's speed changes are motion, not a sensor's drift: the offset alone is removed, not a trend
    # its references unfaded, as every page measured them: fading the end, where the vehicle still runs, moves its
    # acceleration by 0.1-5 % of its RMS and not where its displacement sits (95 % below 3 Hz either way)
    c = condition_reference(t, np.column_stack(out), taper_s=0.25, axes=axes, detrend=False, fade_s=0.0)
    scale = np.array([1.0, y_to_x])[:len(axes)] * hand_unit_peak_m / np.max(np.abs(c.displacement), axis=0)
    return t, c.acc * scale


#: the reference kinds, name -> generator ``(seed, *, duration_s, fs_hz, axes, hand_unit_peak_m, y_to_x)``
KINDS = {"joint-rings": joint_rings_reference, "broadband": broadband_reference}
#: the kind when none is given: the one every documented chapter-4 number was measured on
DEFAULT_KIND = "joint-rings"


def oht_reference(seed: int = 0, *, kind: str = DEFAULT_KIND, **kw) -> tuple[np.ndarray, np.ndarray]:
    """A synthetic reference of ``kind`` (:data:`KINDS`); ``kw`` go to its generator."""
    if kind not in KINDS:
        raise InputError(f"reference kind {kind!r} must be one of {', '.join(KINDS)}")
    return KINDS[kind](seed, **kw)
