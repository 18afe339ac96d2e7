"""Inputs written apart from the project's own generators, the way an outside user would write them.

Nothing here imports the project: these references and currents are what a user brings, and the tests judge
the ILC and the controllers on them.

- :func:`ring_reference`: 3 s at 2 kHz, two axes; 5-14 Hz damped acceleration rings at random times, each with
  an 8 ms onset, plus 3-60 Hz band noise at 15 % of the rings' RMS, high-passed at 2 Hz and tapered over
  0.2 s at both ends, scaled to 0.5-1.0 mm of hand-unit displacement. Its double integral does not return to
  rest, as no measured recording does.
- :func:`bump_record`: written by a second outside hand, as a first-time user would make a "measured" record: 4 s
  at 1 kHz, two axes; 5 (X) and 4 (Y) 6-12 Hz rings from rail-joint bumps, each starting with a velocity step, plus
  20-60 Hz noise at 5 % of the rings' RMS and a sensor offset (+0.03 / -0.04 m/s^2), not tapered, scaled to
  300 / 200 um of 1 Hz high-passed displacement.
- :func:`impact_current`: played actuation-VCA currents: 10-40 ms half-sine pulses of 1-3 A from rest, plus
  2-40 Hz noise.
"""
import numpy as np
from scipy import signal


def _csv(header: str, t: np.ndarray, values: np.ndarray) -> str:
    rows = [header] + [",".join(f"{v:.9g}" for v in row) for row in np.column_stack([t, values])]
    return "\n".join(rows) + "\n"


def ring_reference(seed: int, *, duration_s: float = 3.0, fs_hz: float = 2000.0, axes: int = 2,
                   peak_m: tuple[float, float] = (0.5e-3, 1.0e-3), taper: bool = True,
                   offset_mps2: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """``(t [s], acc (n, axes) [m/s^2])`` of one foreign ring reference (module docstring); ``taper=False``: a
    window cut out of a longer record (the rings already under way at t = 0); ``offset_mps2``: a sensor
    offset added after scaling."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * fs_hz))) / fs_hz
    out = []
    for _ in range(axes):
        a = np.zeros_like(t)
        for t0 in np.sort(rng.uniform(0.2 if taper else -0.3, duration_s - 0.3, rng.integers(4, 9))):
            f = rng.uniform(5.0, 14.0)
            zeta = rng.uniform(0.03, 0.12)
            tau = np.clip(t - t0, 0.0, None)
            onset = np.clip(tau / 0.008, 0.0, 1.0)
            ring = onset * np.exp(-zeta * 2 * np.pi * f * tau) * np.sin(2 * np.pi * f * tau + rng.uniform(0, 2 * np.pi))
            a += (t >= t0) * rng.uniform(0.3, 1.0) * rng.choice([-1.0, 1.0]) * ring
        band = signal.butter(4, [3.0, 60.0], btype="bandpass", fs=fs_hz, output="sos")
        noise = signal.sosfilt(band, rng.standard_normal(len(t)))
        a += 0.15 * np.sqrt(np.mean(a ** 2)) / np.sqrt(np.mean(noise ** 2)) * noise
        a = signal.sosfilt(signal.butter(2, 2.0, btype="highpass", fs=fs_hz, output="sos"), a)
        if taper:
            a *= signal.windows.tukey(len(t), 2 * 0.2 / duration_s)
        # scale by the displacement of the 3-60 Hz content (what a hand unit would show on an encoder)
        x = signal.sosfilt(signal.butter(2, 2.0, btype="highpass", fs=fs_hz, output="sos"),
                           np.cumsum(np.cumsum(a)) / fs_hz ** 2)
        a *= rng.uniform(*peak_m) / np.max(np.abs(x))
        out.append(a + offset_mps2)
    return t, np.column_stack(out)


def bump_record(seed: int = 42) -> tuple[np.ndarray, np.ndarray]:
    """``(t [s], acc (4000, 2) [m/s^2])`` of the second outside hand's record (module docstring)."""
    rng = np.random.default_rng(seed)
    fs, duration = 1000.0, 4.0
    t = np.arange(int(fs * duration)) / fs

    def rings(n):
        a = np.zeros_like(t)
        for t0 in np.sort(rng.uniform(0.1, 3.6, n)):
            f, zeta = rng.uniform(6, 12), rng.uniform(0.03, 0.08)
            amp = rng.uniform(0.5, 1.0) * rng.choice([-1, 1])
            wd, tau = 2 * np.pi * f, t - t0
            m = tau >= 0
            a[m] += amp * np.exp(-zeta * wd * tau[m]) * np.sin(wd * tau[m])
        return a

    def noise(rms):
        spectrum = np.fft.rfft(rng.standard_normal(t.size))
        fr = np.fft.rfftfreq(t.size, 1 / fs)
        spectrum[(fr < 20) | (fr > 60)] = 0
        x = np.fft.irfft(spectrum, t.size)
        return x / x.std() * rms

    def displacement_peak(a):
        spectrum, fr = np.fft.rfft(a - a.mean()), np.fft.rfftfreq(t.size, 1 / fs)
        x = np.zeros_like(spectrum)
        k = fr > 1.0
        x[k] = -spectrum[k] / (2 * np.pi * fr[k]) ** 2
        return np.abs(np.fft.irfft(x, t.size)).max()

    ax, ay = rings(5), rings(4)
    ax *= 300e-6 / displacement_peak(ax)
    ay *= 200e-6 / displacement_peak(ay)
    ax += noise(0.05 * ax.std()) + 0.03
    ay += noise(0.05 * ay.std()) - 0.04
    return t, np.column_stack([ax, ay])


def bump_record_csv(path, seed: int = 42):
    t, acc = bump_record(seed)
    path.write_text(_csv("time_s,acc_x_mps2,acc_y_mps2", t, acc))
    return path


def ring_reference_csv(seed: int, path, **kw):
    t, acc = ring_reference(seed, **kw)
    names = ["acc_x_mps2", "acc_y_mps2"][:acc.shape[1]]
    path.write_text(_csv(",".join(["time_s", *names]), t, acc))
    return path


def impact_current(seed: int, *, duration_s: float = 3.0, fs_hz: float = 10000.0, axes: int = 2):
    """``(t [s], current (n, axes) [A])``: half-sine pulses from rest plus band noise (module docstring)."""
    rng = np.random.default_rng(seed)
    t = np.arange(int(round(duration_s * fs_hz))) / fs_hz
    out = []
    for _ in range(axes):
        i = np.zeros_like(t)
        for t0 in np.sort(rng.uniform(0.2, duration_s - 0.3, rng.integers(3, 7))):
            width = rng.uniform(0.010, 0.040)
            tau = t - t0
            i += np.where((tau >= 0) & (tau < width), rng.choice([-1.0, 1.0]) * rng.uniform(1.0, 3.0)
                         * np.sin(np.pi * np.clip(tau, 0, None) / width), 0.0)
        band = signal.butter(4, [2.0, 40.0], btype="bandpass", fs=fs_hz, output="sos")
        noise = signal.sosfilt(band, rng.standard_normal(len(t)))
        i += 0.1 * noise / np.max(np.abs(noise))
        i[0] = 0.0
        out.append(i)
    return t, np.column_stack(out)


def impact_current_csv(seed: int, path, **kw):
    t, cur = impact_current(seed, **kw)
    names = ["current_x_A", "current_y_A"][:cur.shape[1]]
    path.write_text(_csv(",".join(["time_s", *names]), t, cur))
    return path
