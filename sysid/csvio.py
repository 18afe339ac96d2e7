"""The contract's CSV files: reference accelerations and coil-current profiles.

- reference: ``time_s,acc_x_mps2[,acc_y_mps2]`` [s, m/s^2], any uniform sample rate;
- current: ``time_s,current_x_A[,current_y_A]`` [s, A].

Readers refuse, with one line naming the file and what is wrong: a missing or unexpected header column,
non-numeric or non-finite values, time that is not strictly increasing or not uniform, or a profile too
short to use. Writers return text; the caller writes it atomically.
"""
from __future__ import annotations

from pathlib import Path

import numpy as np

from sysid.plant import InputError

REFERENCE_COLUMNS = ("time_s", "acc_x_mps2", "acc_y_mps2")
CURRENT_COLUMNS = ("time_s", "current_x_A", "current_y_A")
#: a profile shorter than this cannot hold one period of the 1 Hz high-pass [s]
MIN_DURATION_S = 1.0
MIN_SAMPLES = 16
#: allowed jitter of the sample period, relative
UNIFORM_RTOL = 1e-3


def _read(path: str | Path, columns: tuple[str, ...], what: str) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    path = Path(path)
    try:
        text = path.read_text()
    except (OSError, UnicodeDecodeError) as exc:
        raise InputError(f"{path}: cannot read {what} CSV ({getattr(exc, 'strerror', None) or exc})") from None
    lines = [ln for ln in text.splitlines() if ln.strip()]
    if not lines:
        raise InputError(f"{path}: {what} CSV is empty")
    header = tuple(h.strip() for h in lines[0].split(","))
    if header not in (columns[:2], columns):
        raise InputError(f"{path}: {what} CSV header must be {','.join(columns[:2])}[,{columns[2]}], "
                         f"got {','.join(header)}")
    rows = []
    for n, line in enumerate(lines[1:], start=2):
        cells = line.split(",")
        if len(cells) != len(header):
            raise InputError(f"{path}: line {n} has {len(cells)} values, header has {len(header)} columns")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise InputError(f"{path}: line {n} is not numeric: {line.strip()[:60]!r}") from None
    data = np.array(rows, dtype=float).reshape(-1, len(header))
    if not np.all(np.isfinite(data)):
        r, c = np.argwhere(~np.isfinite(data))[0]
        raise InputError(f"{path}: line {r + 2} column {header[c]} is not finite ({data[r, c]})")
    t = data[:, 0]
    if len(t) < MIN_SAMPLES:
        raise InputError(f"{path}: {what} CSV has {len(t)} samples, need at least {MIN_SAMPLES}")
    dts = np.diff(t)
    if np.any(dts <= 0):
        k = int(np.argmax(dts <= 0))
        raise InputError(f"{path}: time_s is not strictly increasing at line {k + 3} ({t[k]} -> {t[k + 1]})")
    dt = float(np.median(dts))
    if np.any(np.abs(dts - dt) > UNIFORM_RTOL * dt):
        k = int(np.argmax(np.abs(dts - dt) > UNIFORM_RTOL * dt))
        raise InputError(f"{path}: time_s is not uniform: step {dts[k]:g} s at line {k + 3} vs {dt:g} s")
    if t[-1] - t[0] < MIN_DURATION_S:
        raise InputError(f"{path}: {what} lasts {t[-1] - t[0]:g} s, need at least {MIN_DURATION_S:g} s")
    return t, data[:, 1:], header[1:]


def read_reference_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, str]:
    """Read a reference acceleration CSV.

    Returns
    -------
    t : ndarray
        Time [s].
    acc : ndarray
        ``(n, n_axes)`` acceleration [m/s^2].
    axes : str
        ``"x"`` or ``"xy"``.
    """
    t, values, cols = _read(path, REFERENCE_COLUMNS, "reference acceleration")
    return t, values, "xy"[:len(cols)]


def read_current_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, str]:
    """Read a coil-current CSV: ``t`` [s], ``(n, n_axes)`` current [A], axes."""
    t, values, cols = _read(path, CURRENT_COLUMNS, "current")
    return t, values, "xy"[:len(cols)]


def _text(columns: tuple[str, ...], t: np.ndarray, values: np.ndarray) -> str:
    values = np.asarray(values, dtype=float).reshape(len(t), -1)
    header = ",".join(columns[:1 + values.shape[1]])
    body = np.column_stack([t, values])
    lines = [header] + [",".join(f"{v:.9g}" for v in row) for row in body]
    return "\n".join(lines) + "\n"


def reference_csv_text(t: np.ndarray, acc: np.ndarray) -> str:
    return _text(REFERENCE_COLUMNS, t, acc)


def current_csv_text(t: np.ndarray, current_a: np.ndarray) -> str:
    return _text(CURRENT_COLUMNS, t, current_a)


def resample(t: np.ndarray, values: np.ndarray, dt: float) -> tuple[np.ndarray, np.ndarray]:
    """Resample a uniform profile onto ``0, dt, 2 dt, ...`` up to its last time (linear interpolation).

    The reference's first sample is placed at time 0.
    """
    t = np.asarray(t, dtype=float) - t[0]
    grid = np.arange(int(np.floor(t[-1] / dt + 1e-9)) + 1) * dt
    v = np.asarray(values, dtype=float).reshape(len(t), -1)
    return grid, np.column_stack([np.interp(grid, t, v[:, c]) for c in range(v.shape[1])])
