"""The contract's CSV files: reference accelerations, coil-current profiles and frequency responses.

- reference: ``time_s,acc_x_mps2[,acc_y_mps2]`` [s, m/s^2], any uniform sample rate;
- current: ``time_s,current_x_A[,current_y_A]`` [s, A];
- frequency response: ``f_hz,mag,phase_deg`` [Hz, output unit per A, deg] (:func:`read_frf_csv`).

Readers refuse, with one line naming the file (and the line) and what is wrong: a missing or unexpected header
column, non-numeric or non-finite values, time that is not strictly increasing or not uniform (a timestamp more
than :data:`GRID_TOL_PERIODS` of a sample period, plus half the last digit it is written to, off the record's
uniform time base, the rounding counted up to :data:`ROUNDING_MAX_PERIODS`), a profile too short to use, or a
reference channel that holds one value throughout. Timestamp jitter and rounding within that tolerance are taken
for the logger's: the times returned are the uniform base fitted to them (least squares), or the times as read
where they lie on it already. Lines starting with ``#`` are comments; the last of them before the data may be the
header (numpy's ``savetxt``). Writers return text; the caller writes it atomically.
"""
from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from sysid.plant import InputError

REFERENCE_COLUMNS = ("time_s", "acc_x_mps2", "acc_y_mps2")
CURRENT_COLUMNS = ("time_s", "current_x_A", "current_y_A")
FRF_COLUMNS = ("f_hz", "mag", "phase_deg")
#: a frequency response with fewer points holds no shape to fit
MIN_FRF_POINTS = 10
#: a profile shorter than this cannot hold one period of the 1 Hz high-pass [s]
MIN_DURATION_S = 1.0
MIN_SAMPLES = 16
#: the largest hand-unit acceleration a record may hold [m/s^2], about 1000 g: an OHT hand unit's peaks are
#: below 10 m/s^2 (thesis Figures 4-9 to 4-12), an accelerometer for it saturates at 2-50 g
MAX_ACCELERATION_MPS2 = 1e4
#: how far a timestamp may lie off the record's uniform time base, in sample periods: a DAQ's timestamp jitter
#: and rounding (a 2048 Hz record logged to the microsecond is off by up to 0.001 periods) pass, a dropped or
#: doubled sample (0.5 periods off the fitted grid, or more) does not
GRID_TOL_PERIODS = 0.05
#: how far one step may differ from the record's median step, in sample periods: a dropped sample (one period
#: more) is found where it happens; jitter within :data:`GRID_TOL_PERIODS` moves a step by twice that at most
STEP_TOL_PERIODS = 0.5
#: the most a timestamp's rounding to its last written digit is allowed to have moved it, in sample periods: with
#: two such timestamps a step still tells a dropped sample (2048 Hz written to 4 decimals rounds by up to 0.10)
ROUNDING_MAX_PERIODS = 0.2
#: a timestamp this close to the uniform base (in periods) is the base already: kept as read, to the bit
_ON_BASE_PERIODS = 1e-9


def _cells(line: str) -> list[str]:
    """The comma-separated fields of ``line``, stripped of blanks and of the double quotes some exporters put around
    every field; a trailing comma's empty field is dropped."""
    cells = [c.strip().strip('"').strip() for c in line.split(",")]
    return cells[:-1] if len(cells) > 1 and cells[-1] == "" else cells


def _lines(path: Path, allowed: tuple[tuple[str, ...], ...], what: str) -> tuple[tuple[str, ...], list]:
    """The header (lower-cased cells, one of ``allowed`` if it is one) and the ``(line number, text)`` of the lines
    after it: blank lines and ``#`` comments left out, a header written as the last comment before the data
    (numpy's ``savetxt``) read as the header."""
    try:
        raw = path.read_bytes()
    except OSError as exc:
        raise InputError(f"{path}: cannot read {what} CSV ({exc.strerror or exc})") from None
    # a spreadsheet's "CSV UTF-8" starts with a byte-order mark; a comment may hold a logger's own code page (its
    # bytes are not read), a header or a value may not
    raw = raw.removeprefix(b"\xef\xbb\xbf")
    try:
        text, foreign = raw.decode("utf-8"), False
    except UnicodeDecodeError:
        text, foreign = raw.decode("utf-8", errors="surrogateescape"), True
    # (line number in the file, text) of every line that is not blank, and of the comments among them
    numbered = [(n, ln) for n, ln in enumerate(text.splitlines(), start=1) if ln.strip()]
    lines = [(n, ln) for n, ln in numbered if not ln.lstrip().startswith("#")]
    for n, ln in lines if foreign else ():  # which line holds the bytes that are not UTF-8, if a comment does not
        try:
            ln.encode("utf-8")
        except UnicodeEncodeError:
            raise InputError(f"{path}: line {n} is not UTF-8 text (a byte of another code page?): "
                             f"{ln.encode('utf-8', errors='replace').decode()[:60]!r}") from None
    if not lines:
        raise InputError(f"{path}: {what} CSV is empty")
    header = tuple(h.lower() for h in _cells(lines[0][1]))
    if header not in allowed:
        before = [ln for n, ln in numbered if n < lines[0][0] and ln.lstrip().startswith("#")]
        commented = tuple(h.lower() for h in _cells(before[-1].lstrip()[1:])) if before else ()
        if commented in allowed:
            header, lines = commented, [(0, "")] + lines
    return header, lines


def _read(path: str | Path, columns: tuple[str, ...], what: str) -> tuple[np.ndarray, np.ndarray, tuple[str, ...]]:
    path = Path(path)
    allowed = (tuple(c.lower() for c in columns[:2]), tuple(c.lower() for c in columns))
    header, lines = _lines(path, allowed, what)
    if header not in allowed:
        raise InputError(f"{path}: {what} CSV header must be {','.join(columns[:2])}[,{columns[2]}], got "
                         f"{lines[0][1].strip()[:80]!r}{_header_hint(lines[0][1], header, columns)}")
    header = columns[:len(header)]
    rows, line_of = [], np.array([n for n, _ in lines[1:]], dtype=int)
    resolution = []  # each timestamp's last written digit [s]: it is off its true time by up to half of that
    for n, line in lines[1:]:
        cells = _cells(line)
        if len(cells) == len(header) - 1 and line.rstrip().endswith(","):  # the trailing comma's field is the last
            raise InputError(f"{path}: line {n} column {header[-1]} is empty")
        if len(cells) != len(header):
            raise InputError(f"{path}: line {n} has {len(cells)} values, header has {len(header)} columns")
        try:
            rows.append([float(c) for c in cells])
        except ValueError:
            raise InputError(f"{path}: line {n} is not numeric: {line.strip()[:60]!r}") from None
        resolution.append(_last_digit(cells[0]))
    data = np.array(rows, dtype=float).reshape(-1, len(header))
    if not np.all(np.isfinite(data)):
        r, c = np.argwhere(~np.isfinite(data))[0]
        raise InputError(f"{path}: line {line_of[r]} column {header[c]} is not finite ({data[r, c]})")
    t = data[:, 0]
    if len(t) < MIN_SAMPLES:
        raise InputError(f"{path}: {what} CSV has {len(t)} samples, need at least {MIN_SAMPLES}")
    dts = np.diff(t)
    if np.any(dts <= 0):
        k = int(np.argmax(dts <= 0))
        raise InputError(f"{path}: time_s is not strictly increasing at line {line_of[k + 1]} "
                         f"({float(t[k])!r} -> {float(t[k + 1])!r} s)")
    step = float(np.median(dts))
    # how far rounding to its last written digit may have moved each timestamp [s], as far as the checks can
    # allow it and still find a dropped sample (exact times written to few digits, 0.001 s at 1 kHz, are common)
    half = np.minimum(0.5 * np.array(resolution), ROUNDING_MAX_PERIODS * step)
    written = float(np.median(resolution))  # most timestamps' last digit (an exact 0.5 among them writes fewer)
    coarse = "" if written <= 2 * ROUNDING_MAX_PERIODS * step else (
        f"; or, if no sample is missing, its timestamps are written to {written:g} s, too coarse to check at this "
        f"rate: write them with more digits")
    rounding = half[:-1] + half[1:]  # how far rounding alone can move each step [s]
    jump = np.abs(dts - step) > STEP_TOL_PERIODS * step + rounding
    def refuse_misplaced() -> None:
        """A record refused below, whose timestamps are off at one timestamp alone, is named for that timestamp."""
        off_by = _misplaced(dts, step, rounding)
        if off_by is not None:
            k, late = off_by
            raise InputError(f"{path}: time_s is not uniform: line {line_of[k]} (t = {float(t[k])!r} s) is "
                             f"{late / step:+.2f} sample periods off its neighbours' steps of {step:.6g} s: a "
                             f"timestamp written wrong; correct it, or resample the record onto one rate "
                             f"first{coarse}")

    if jump.any():  # a dropped or doubled sample, or a change of rate, at one place
        refuse_misplaced()
        i = int(np.argmax(jump))
        raise InputError(f"{path}: time_s is not uniform: step {float(dts[i]):.6g} s to line {line_of[i + 1]} "
                         f"(t = {float(t[i + 1])!r} s) against the record's {step:.6g} s: a dropped sample or a "
                         f"change of rate cannot be played; resample the record onto one rate first{coarse}")
    # steps of two lengths, neither rare enough to be the jump
    if np.max(dts - rounding) > (1.0 + STEP_TOL_PERIODS) * np.min(dts + rounding):
        refuse_misplaced()
        other = np.abs(dts - dts[0]) > STEP_TOL_PERIODS * dts[0] + rounding + rounding[0]
        i = int(np.argmax(other)) if other.any() else int(np.argmax(np.abs(dts - dts[0])))
        raise InputError(f"{path}: time_s is not uniform: steps of {float(dts[0]):.6g} s and {float(dts[i]):.6g} s "
                         f"both occur (the first such step to line {line_of[i + 1]}, t = {float(t[i + 1])!r} s): "
                         f"samples dropped at regular intervals, or two rates mixed, cannot be played; resample the "
                         f"record onto one rate first{coarse}")
    # the record's uniform time base, fitted to every timestamp (its ends jitter too); a timestamp may sit a
    # little off it
    k = np.arange(len(t))
    dt, t0 = (float(v) for v in np.polyfit(k, t, 1))
    base = t0 + k * dt
    off = np.abs(t - base) / dt
    tol = GRID_TOL_PERIODS + half / dt  # jitter, and rounding to the digit each timestamp is written to
    if np.any(off > tol):  # a rate that drifts, or a clock that jumps by less than a step's check sees
        refuse_misplaced()
        # one step that holds most of the timestamps' spread about the base, and that the timestamps after it
        # keep (one late timestamp comes back), is a jump there, not a drift
        j = int(np.argmax(np.abs(dts - step)))
        on_step = t - t[0] - np.arange(len(t)) * step  # each timestamp against the median step from the first
        shift = float(np.median(on_step[j + 1:]) - np.median(on_step[:j + 1]))
        if (abs(dts[j] - step) >= 0.5 * float(np.ptp(t - base))
                and abs(shift - (dts[j] - step)) <= 0.25 * abs(dts[j] - step)):
            raise InputError(f"{path}: time_s is not uniform: the clock jumps by {1e3 * (dts[j] - step):+.3g} ms "
                             f"({(dts[j] - step) / step:+.2f} sample periods) to line {line_of[j + 1]} (t = "
                             f"{float(t[j + 1])!r} s), the record's step elsewhere {step:.6g} s: samples before and "
                             f"after it are not on one time base; resample the record onto one rate first{coarse}")
        i = int(np.argmax(off > tol))
        raise InputError(f"{path}: time_s is not uniform: line {line_of[i]} (t = {float(t[i])!r} s) lies "
                         f"{off[i]:.2f} sample periods off the record's uniform time base of {dt:.6g} s (allowed "
                         f"{tol[i]:.3g}: timestamp jitter and the rounding of its last digit): the rate drifts; "
                         f"resample the record onto one rate first{coarse}")
    duration = len(t) * dt  # samples / rate, as a record of n samples at fs lasts n / fs
    if duration < MIN_DURATION_S * (1.0 - 1e-6):  # the fitted rate of rounded timestamps is off by a little
        raise InputError(f"{path}: {what} lasts {duration:g} s ({len(t)} samples at {1.0 / dt:.6g} Hz), need at "
                         f"least {MIN_DURATION_S:g} s")
    # jitter is the logger's, not the samples': they were taken on the uniform base
    return (t if np.all(off <= _ON_BASE_PERIODS) else base), data[:, 1:], header[1:]


def _misplaced(dts: np.ndarray, step: float, rounding: np.ndarray) -> tuple[int, float] | None:
    """``(i, off)`` where timestamp ``i`` alone lies ``off`` [s] off its place, the samples on theirs: the steps
    either side of it off by as much the other way (or the one step beside an end timestamp), every other step
    within what the jitter of two timestamps and their ``rounding`` allow; None otherwise."""
    dev = dts - step
    tol = 2 * GRID_TOL_PERIODS * step + rounding
    bad = np.flatnonzero(np.abs(dev) > tol)
    if len(bad) == 2 and bad[1] == bad[0] + 1 and abs(dev[bad[0]] + dev[bad[1]]) <= tol[bad[0]] + tol[bad[1]]:
        return int(bad[1]), float(dev[bad[0]])
    if len(bad) == 1 and bad[0] in (0, len(dts) - 1):  # the first or the last timestamp
        return (0, float(-dev[0])) if bad[0] == 0 else (len(dts), float(dev[-1]))
    return None


def _last_digit(cell: str) -> float:
    """The place of a number's last written digit [its unit]: ``0.0005`` -> 1e-4, ``4.8828e-04`` -> 1e-8, ``12``
    -> 1."""
    mantissa, _, exponent = cell.strip().lower().partition("e")
    return 10.0 ** (int(exponent or 0) - len(mantissa.partition(".")[2]))


def _separator_hint(line: str) -> str:
    """'; fields must be separated by commas, ...' for a header in tabs or semicolons (a spreadsheet's export), or
    ''."""
    if "," not in line and ("\t" in line or ";" in line):
        return f"; fields must be separated by commas, not {'tabs' if chr(9) in line else 'semicolons'}"
    return ""


def _header_hint(line: str, header: tuple[str, ...], columns: tuple[str, ...]) -> str:
    """What to change in a header that is not the contract's (``header`` lower-cased cells), or ''."""
    want = tuple(c.lower() for c in columns)
    separator = _separator_hint(line)
    if separator:
        return separator
    hints = []
    first = [w for w in re.split(r"[\s_\[\]()]+", header[0]) if w] if header else []
    if first[:1] in (["t"], ["time"]) and "ms" in first:
        hints.append("time in ms: divide it by 1000 and name the column time_s")
    if any(h.endswith("_ma") for h in header) and "current_x_A" in columns:
        hints.append("a current in mA: divide it by 1000 and name the columns current_x_A, current_y_A")
    if any(h.endswith("_g") for h in header) and "acc_x_mps2" in columns:
        hints.append("a record in g: multiply by 9.81 and name the columns acc_x_mps2, acc_y_mps2")
    if len(header) > len(want) and header[:len(want)] == want:
        hints.append(f"a column past {columns[-1]} ({header[len(want)]}): the twin has X and Y, leave it out")
    if any(c in h for h in header for c in "[( "):
        unit = {"time_s": "s", "acc_x_mps2": "m/s^2", "current_x_A": "A"}
        hints.append(f"the units are in the names ({', '.join(f'{c} in {unit[c]}' for c in columns[:2])}), not in "
                     f"brackets")
    if len(header) <= len(want) and sorted(header) == sorted(want[:len(header)]) and header != want[:len(header)]:
        hints.append("the same columns in this order: " + ",".join(columns[:len(header)]))
    return "".join(f"; {h}" for h in hints)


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
    for c, name in enumerate(cols):
        k = int(np.argmax(np.abs(values[:, c])))
        if abs(values[k, c]) > MAX_ACCELERATION_MPS2:
            raise InputError(f"{path}: {name} reaches {values[k, c]:.3g} m/s^2 at t = {t[k]:g} s, beyond any hand "
                             f"unit's acceleration ({MAX_ACCELERATION_MPS2:g} m/s^2, about 1000 g): a corrupt sample, or "
                             f"a unit of its own?")
        if np.ptp(values[:, c]) == 0.0:
            # nothing to learn on that axis, and every error relative to it is a division by zero
            raise InputError(f"{path}: {name} holds {values[0, c]:g} m/s^2 throughout: a dead channel? A record of "
                             f"X alone has the columns time_s,acc_x_mps2 (a record of Y alone cannot be played)")
    return t, values, "xy"[:len(cols)]


def read_current_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray, str]:
    """Read a coil-current CSV: ``t`` [s], ``(n, n_axes)`` current [A], axes."""
    t, values, cols = _read(path, CURRENT_COLUMNS, "current")
    return t, values, "xy"[:len(cols)]


def read_frf_csv(path: str | Path) -> tuple[np.ndarray, np.ndarray]:
    """Read a frequency response, ``f_hz,mag,phase_deg`` (the sweep's ``frf.csv``): the output per input current
    at each frequency, ``mag`` in the output's SI unit per A (m/A for a hand-unit position) and ``phase_deg`` in
    degrees (wrapped or not).

    Returns
    -------
    f_hz : ndarray
        Frequencies [Hz], strictly increasing, > 0.
    response : ndarray
        Complex response at each [output unit per A].
    """
    path = Path(path)
    header, lines = _lines(path, (tuple(c.lower() for c in FRF_COLUMNS),), "frequency response")
    if header != tuple(c.lower() for c in FRF_COLUMNS):
        line = lines[0][1]
        raise InputError(f"{path}: frequency response CSV header must be {','.join(FRF_COLUMNS)} (mag in the "
                         f"output's unit per A, phase in degrees), got {line.strip()[:80]!r}{_separator_hint(line)}")
    rows = []
    for n, line in lines[1:]:
        cells = _cells(line)
        if len(cells) != len(FRF_COLUMNS):
            raise InputError(f"{path}: line {n} has {len(cells)} values, header has {len(FRF_COLUMNS)} columns")
        try:
            row = [float(c) for c in cells]
        except ValueError:
            raise InputError(f"{path}: line {n} is not numeric: {line.strip()[:60]!r}") from None
        if not np.all(np.isfinite(row)):
            raise InputError(f"{path}: line {n} is not finite: {line.strip()[:60]!r}")
        if not (row[0] > 0 and row[1] > 0):
            hint = "; a magnitude in dB? write mag as 10^(dB/20)" if row[0] > 0 and row[1] <= 0 else ""
            raise InputError(f"{path}: line {n}: f_hz and mag must be > 0, got {row[0]:g} Hz, {row[1]:g}{hint}")
        if rows and not row[0] > rows[-1][0]:
            raise InputError(f"{path}: f_hz is not strictly increasing at line {n} ({rows[-1][0]:g} -> {row[0]:g} Hz)")
        rows.append(row)
    if len(rows) < MIN_FRF_POINTS:
        raise InputError(f"{path}: frequency response CSV has {len(rows)} frequencies, need at least "
                         f"{MIN_FRF_POINTS}")
    f, mag, phase = np.array(rows).T
    return f, mag * np.exp(1j * np.radians(phase))


def frf_csv_text(f_hz: np.ndarray, response: np.ndarray) -> str:
    """``f_hz,mag,phase_deg`` text of a complex response, its phase unwrapped (:func:`read_frf_csv` reads it
    back)."""
    h = np.asarray(response, dtype=complex)
    phase = np.degrees(np.unwrap(np.angle(h)))
    rows = [",".join(FRF_COLUMNS)] + [f"{f:.6g},{m:.9g},{p:.6f}"
                                      for f, m, p in zip(np.asarray(f_hz, dtype=float), np.abs(h), phase)]
    return "\n".join(rows) + "\n"


def _text(columns: tuple[str, ...], t: np.ndarray, values: np.ndarray) -> str:
    values = np.asarray(values, dtype=float).reshape(len(t), -1)
    header = ",".join(columns[:1 + values.shape[1]])
    body = np.column_stack([t, values]) + 0.0  # + 0.0: a negative zero is written as 0, not -0
    # time with 15 digits (a record logged at a large absolute time keeps its sample period), values with 9
    lines = [header] + [f"{row[0]:.15g}," + ",".join(f"{v:.9g}" for v in row[1:]) for row in body]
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
