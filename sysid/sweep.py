"""Stepped-sine lock-in sweep with amplitude adaptation (thesis section 3.2.1, eqs 3.3-3.7).

At each frequency the plant is excited with ``I[k] sin(2 pi f t)``, the transient settles, and 10 periods
are correlated with sin and cos (:func:`sysid.lockin.lockin`). Settling is watched, not guessed: the
response of each period is locked in and compared with the next one, and a period is settled once the next
agrees with it to ``settle_tol`` (lightly damped resonances wait longer, the rest of the grid does not wait at
all): the first settled period opens the 10-period window, and the period that showed the agreement is its
second. The current
follows eqs 3.5-3.7:
``I[k] = I[0] / ratio[k]`` with ``ratio[k] = |H[k-1]| / |H[0]|``, i.e. ``I[k] = x_target / |H[k-1]|``,
which keeps the output near ``x_target`` (200 um in the thesis) as the gain changes. The sine phase runs on
continuously from one frequency to the next, as on the testbed, so each step starts near steady state.

The grid is split into contiguous blocks of equal simulated time, one per plant copy, run side by side
(``mujoco.batch`` threads on the twin): each block is a sweep of its own, started by a short pilot at
its first frequency that sets ``I`` there (the thesis sets ``I[0]`` by hand); where the pilot's response is
still building up (a block that starts on a lightly damped resonance), the pilot runs on a period at a time
until two agree, so that the current it sets does not overshoot the target. Settling is not known in
advance, so a copy whose block ends first takes over the upper part of the longest remaining block
(with a pilot of its own) instead of idling. The split depends on simulated samples only: the same grid on
the same number of copies (``parallel``; default the machine's cores) gives the same result.
"""
from __future__ import annotations

import os
import time
from dataclasses import dataclass, field

import numpy as np

from controllers.constants import SWEEP_AMPLITUDE_M
from sysid.lockin import lockin
from sysid.plant import InputError, Plant, check_plant, index_of
from sysid.progress import progress_bar

#: the most frequencies a grid holds: the thesis' hand-unit grid has 249, and each frequency dwells for ten or more
#: of its periods
MAX_FREQUENCIES = 10000


def frequency_grid(fmin_hz: float, fmax_hz: float, df_hz: float) -> np.ndarray:
    """``fmin, fmin + df, ..., fmax`` [Hz], inclusive; refuses empty or non-positive grids."""
    for name, v in (("fmin", fmin_hz), ("fmax", fmax_hz), ("df", df_hz)):
        if not np.isfinite(v) or v <= 0:
            raise InputError(f"sweep {name} = {v} Hz must be a positive number")
    if fmax_hz < fmin_hz:
        raise InputError(f"sweep grid is empty: fmax = {fmax_hz} Hz < fmin = {fmin_hz} Hz")
    n = int(np.floor((fmax_hz - fmin_hz) / df_hz + 1e-9)) + 1
    if n > MAX_FREQUENCIES:
        raise InputError(f"sweep grid {fmin_hz:g}-{fmax_hz:g} Hz every {df_hz:g} Hz has {n:.3g} frequencies, more than "
                         f"{MAX_FREQUENCIES} (each one dwells for periods of its own): a coarser --df or a narrower band")
    return fmin_hz + df_hz * np.arange(n)


def check_grid(f_hz: np.ndarray, dt: float) -> np.ndarray:
    """Refuse an empty grid, non-positive, non-finite or unsorted frequencies, or any at/above Nyquist."""
    f = np.asarray(f_hz, dtype=float).ravel()
    if f.size == 0:
        raise InputError("sweep grid is empty")
    if not np.all(np.isfinite(f)) or np.any(f <= 0):
        raise InputError("sweep frequencies must be finite and > 0 Hz")
    nyquist = 0.5 / dt
    if f.max() >= nyquist:
        raise InputError(f"sweep frequency {f.max():g} Hz is at or above the Nyquist frequency {nyquist:g} Hz "
                         f"of the plant's {dt:g} s sampling")
    if np.any(np.diff(f) <= 0):
        raise InputError("sweep frequencies must be strictly increasing")
    return f


@dataclass
class SweepResult:
    """Measured frequency response ``output / input`` (e.g. m/A) on the grid."""

    f_hz: np.ndarray
    response: np.ndarray
    current_amplitude_a: np.ndarray
    output_amplitude: np.ndarray
    input: str
    output: str
    dt: float
    simulated_s: float
    wall_s: float
    meta: dict = field(default_factory=dict)

    @property
    def magnitude(self) -> np.ndarray:
        return np.abs(self.response)

    @property
    def phase_deg(self) -> np.ndarray:
        """Unwrapped phase [deg]."""
        return np.degrees(np.unwrap(np.angle(self.response)))


@dataclass
class _Block:
    freqs: np.ndarray  # indices into the grid
    pos: int = 0
    phase: str = "pilot"
    left: int = 0
    amp: float = 0.0
    theta: float = 0.0
    theta0: float = 0.0
    filled: int = 0
    buf: np.ndarray | None = None
    settled: int = 0  # samples settled at this frequency
    last: complex | None = None  # lock-in of the previous settling period
    taken_over: int = 0  # parts of other blocks this copy has taken over
    pilot_tol: float | None = None  # a pilot from a moving state repeats until it agrees to this fraction
    resets_left: int = 0  # times the current may still be set again at this frequency from its own settled gain


# A block taken over starts from a copy still ringing at its last frequency, not from rest: its pilot
# repeats a period at a time until two lock-ins agree this closely, so the current it sets (eq 3.7) is
# not skewed by that ringing (measured on eq 3.8 as the plant: 100x too little current without it).
_TAKE_OVER_PILOT_TOL = 0.05

# A pilot measures the gain at its own small current, not at the target amplitude, and on a nonlinear plant the
# two differ: the bearing's Coulomb friction on hand_unit_x halved the gain a 0.1 A pilot saw at 18.9 Hz, so the
# current it set drove 415 um instead of 200 (the lock-in there 5.5 % off the sweep's own neighbours). So at a
# block's first frequency, once the output settles, an amplitude this far off the target sets the current again
# from the settled gain, at most _PILOT_RESETS times; later frequencies take theirs from the one before (eq 3.7).
_PILOT_AMPLITUDE_TOL = 0.05
_PILOT_RESETS = 3


def _new_block(freqs: np.ndarray, n_pilot: np.ndarray, rule: "_SettleRule", pilot_a: float,
               taken_over: int = 0) -> _Block:
    """A block of ``freqs`` (grid indices) that starts with a pilot at its first frequency."""
    k = freqs[0]
    n_window, n_period = rule.n_window, rule.n_period
    return _Block(freqs=freqs, phase="pilot", left=int(n_pilot[k]), amp=pilot_a, taken_over=taken_over,
                  pilot_tol=_TAKE_OVER_PILOT_TOL if taken_over else None,
                  buf=np.empty(int(max(n_window[freqs].max(), 2 * n_period[freqs].max(), n_pilot[k]))))


def _left_in(b: _Block, cost: np.ndarray, rule: "_SettleRule") -> int:
    """Samples block ``b`` still needs at its current frequency, at least (no further adaptive settling)."""
    k = b.freqs[b.pos]
    if b.phase == "window":
        return b.left
    if b.phase == "pilot":
        return b.left + int(cost[k])
    # the minimum settling still to come, then the window from the period before the one that agrees (a
    # one-period window ends with that comparison)
    p = int(rule.n_period[k])
    return b.left + max(0, rule.min_periods * p - b.settled - p) + max(int(rule.n_window[k]), 2 * p) - 2 * p


def _take_over(blocks: list[_Block], j: int, cost: np.ndarray, rule: "_SettleRule", n_pilot: np.ndarray,
               pilot_a: float) -> bool:
    """Copy ``j`` finished its block: give it the upper part of the block with the most work left, split
    where the two copies' remaining work is most even, if that ends both sooner by more than the pilot
    it costs. Returns whether it took over. Not when ``max_settle_s`` is 0: the taken-over pilot could not
    wait for the copy's ringing to die down."""
    if rule.max_samples <= 0:
        return False
    best, best_left = None, 0
    for i, b in enumerate(blocks):
        if b.phase == "done" or b.pos + 1 >= len(b.freqs):
            continue
        left = _left_in(b, cost, rule) + int(cost[b.freqs[b.pos + 1:]].sum())
        if left > best_left:
            best, best_left = i, left
    if best is None:
        return False
    b = blocks[best]
    tail = b.freqs[b.pos + 1:]
    # thief's work if it takes tail[s:]: its pilot plus the frequencies; the owner keeps the rest
    suffix = np.cumsum(cost[tail][::-1])[::-1]
    thief = n_pilot[tail] + suffix
    span = np.maximum(thief, best_left - suffix)
    s = int(np.argmin(span))
    if span[s] >= best_left - n_pilot[tail[s]]:
        return False
    blocks[j] = _new_block(tail[s:], n_pilot, rule, pilot_a, blocks[j].taken_over + 1)
    b.freqs = b.freqs[:b.pos + 1 + s]
    return True


def _blocks(cost: np.ndarray, n: int) -> list[np.ndarray]:
    """Split ``range(len(cost))`` into ``n`` contiguous non-empty blocks of about equal total cost."""
    n = max(1, min(n, len(cost)))
    edges = np.searchsorted(np.cumsum(cost), np.sum(cost) * np.arange(1, n) / n)
    edges = np.unique(np.clip(edges, 1, len(cost) - 1)) if n > 1 else []
    return [b for b in np.split(np.arange(len(cost)), edges) if len(b)]


def sweep(plant: Plant, f_hz: np.ndarray, *, input: str = "disturbance_x", output: str = "hand_unit_pos_x",
          target_amplitude: float = SWEEP_AMPLITUDE_M, pilot_current_a: float = 0.1, periods: int = 10,
          settle_tol: float = 3e-3, min_settle_periods: int = 2, max_settle_s: float = 10.0,
          pilot_periods: float = 2.0, parallel: int | None = None, progress: bool = True) -> SweepResult:
    """Measure the frequency response ``output / input`` of ``plant`` on the grid ``f_hz``.

    Parameters
    ----------
    plant : Plant
    f_hz : ndarray
        Increasing frequencies [Hz], all below the plant's Nyquist frequency.
    input, output : str
        Plant input (coil current [A]) and output names.
    target_amplitude : float
        Output amplitude the current adapts to (eqs 3.5-3.7) [output unit, m for positions]; 200 um in the
        thesis, within the small-angle assumption of the hoist cables.
    pilot_current_a : float
        Current amplitude of the pilot at each block's first frequency [A].
    periods : int
        Periods correlated by the lock-in (10 in the thesis).
    settle_tol : float
        A period is settled when the next period's lock-in differs from its own by less than this fraction.
    min_settle_periods : int
        Periods always watched after a frequency step, at least 2 (a period is settled when the next agrees with
        it); the first of the last two, once settled, is the window's first period, the second its second.
    max_settle_s : float
        Longest wait for settling at one frequency and current [s] (the window then starts regardless); a block's
        first frequency may set its current again (up to three times) and wait that long for each.
    pilot_periods : float
        Length of the pilot [periods].
    parallel : int, optional
        Blocks run side by side (default: cores, at most ``plant.max_parallel``).
    progress : bool
        Show a progress bar (simulated seconds).
    """
    check_plant(plant)
    f = check_grid(f_hz, plant.dt)
    for name, v in (("target amplitude", target_amplitude), ("pilot current", pilot_current_a)):
        if not np.isfinite(v) or v <= 0:
            raise InputError(f"sweep {name} = {v} must be > 0")
    if periods < 1 or min_settle_periods < 1 or not settle_tol > 0 or max_settle_s < 0 or pilot_periods <= 0:
        raise InputError("sweep periods and settle periods must be >= 1, settle_tol > 0, max_settle_s >= 0 "
                         "and pilot periods > 0")
    i_in = index_of(plant.inputs, input, "input")
    i_out = index_of(plant.outputs, output, "output")
    dt = plant.dt
    i_max = sine_limit(plant, i_in)
    n_window = np.maximum(1, np.round(periods / (f * dt))).astype(np.int64)
    n_period = np.maximum(1, np.round(1.0 / (f * dt))).astype(np.int64)
    n_pilot = np.maximum(1, np.round(pilot_periods / (f * dt))).astype(np.int64)
    nb = parallel or min(plant.max_parallel, os.cpu_count() or 1)
    # settling is watched by comparing a period with the next: two periods at least
    min_periods = max(int(min_settle_periods), 2)
    # the unavoidable time per frequency: the periods watched before the last two, then the window, which
    # holds those two (or ends with the second, a one-period window)
    cost = (min_periods - 2) * n_period + np.maximum(n_window, 2 * n_period)
    pilot_a = float(min(pilot_current_a, i_max))
    rule = _SettleRule(n_window, n_period, min_periods, int(round(max_settle_s / dt)), settle_tol)
    blocks = [_new_block(idx, n_pilot, rule, pilot_a) for idx in _blocks(cost, min(nb, plant.max_parallel))]
    # progress in simulated seconds: the minimum; adaptive settling and split blocks add to it as they happen
    total = int(sum(n_pilot[b.freqs[0]] for b in blocks) + cost.sum())

    response = np.full(len(f), np.nan + 0j)
    amp_in = np.zeros(len(f))
    unsettled = np.zeros(len(f), dtype=bool)  # the window started after max_settle_s, not settled
    reset = np.zeros(len(f), dtype=bool)  # the current set again after the pilot (the output off the target)
    plant.reset(len(blocks))
    bar = _progress(total, dt, progress, f"sweep {output}/{input}")
    t0 = time.perf_counter()
    simulated = 0
    try:
        while True:
            active = [j for j, b in enumerate(blocks) if b.phase != "done"]
            if not active:
                break
            n = min(blocks[j].left for j in active)
            u = np.zeros((len(active), n, len(plant.inputs)))
            steps = np.arange(n)
            thetas = []
            for row, j in enumerate(active):
                b = blocks[j]
                w = 2 * np.pi * f[b.freqs[b.pos]] * dt
                th = b.theta + w * steps
                u[row, :, i_in] = b.amp * np.sin(th)
                thetas.append(th)
                b.theta = float((b.theta + w * n) % (2 * np.pi))
            # every copy active: the plain call, which a one-copy plant (hardware) need not know more of
            y = plant.advance(u) if len(active) == len(blocks) else plant.advance(u, copies=active)
            y = _readings(y, (len(active), n, len(plant.outputs)), i_out, output, [f[blocks[j].freqs[blocks[j].pos]]
                                                                                  for j in active])
            for row, j in enumerate(active):
                b = blocks[j]
                if b.filled == 0:  # every phase (pilot, settle period, window) is locked in at its end
                    b.theta0 = float(thetas[row][0])
                b.buf[b.filled:b.filled + n] = y[row]
                b.filled += n
                b.left -= n
                if b.left == 0:
                    extra = _advance_block(b, f, rule, dt, target_amplitude, i_max, response, amp_in, unsettled,
                                           reset)
                    if b.phase == "done":
                        taken = _take_over(blocks, j, cost, rule, n_pilot, pilot_a)
                        extra += int(n_pilot[blocks[j].freqs[0]]) if taken else 0
                    if extra:
                        bar.total = round(bar.total + extra * dt, 3)
            simulated += n * len(active)
            bar.total = max(bar.total, round(simulated * dt, 3))  # rounding of the running estimate
            bar.update(round(simulated * dt, 3) - bar.n)
    finally:
        bar.close()
    wall = time.perf_counter() - t0
    return SweepResult(f, response, amp_in, np.abs(response) * amp_in, input, output, dt, simulated * dt, wall,
                       {"periods": periods, "settle_tol": settle_tol, "min_settle_periods": min_settle_periods,
                        "max_settle_s": max_settle_s, "target_amplitude": target_amplitude,
                        "pilot_current_a": pilot_current_a, "blocks": len(blocks),
                        "blocks_taken_over": sum(b.taken_over for b in blocks),
                        # where the measurement is weaker than asked: no settling seen, or the current capped
                        # (the output then below the target amplitude)
                        "unsettled_hz": f[unsettled].tolist(),
                        # where a pilot's current missed the target amplitude (a nonlinear plant) and was set again
                        "current_reset_hz": f[reset].tolist(),
                        "at_current_limit_hz": f[amp_in >= i_max * (1.0 - 1e-12)].tolist()})


def sine_limit(plant: Plant, i_in: int) -> float:
    """The largest sine amplitude [A] input ``i_in`` of ``plant`` takes: the smaller side of its limits, which must
    straddle zero (:class:`InputError` otherwise, naming them)."""
    lim = np.asarray(plant.input_limits, dtype=float)
    if lim.shape != (len(plant.inputs), 2):
        raise InputError(f"plant input_limits must be (inputs={len(plant.inputs)}, 2) [A] as (low, high) rows, "
                         f"got shape {lim.shape}")
    lo, hi = lim[i_in]
    if np.isnan(lo) or np.isnan(hi) or not lo < 0.0 < hi:  # +-inf: no limit
        raise InputError(f"plant input {plant.inputs[i_in]!r} limits [{lo:g}, {hi:g}] A must straddle zero: a sine "
                         f"needs both signs")
    return float(min(-lo, hi))


def _readings(y, shape: tuple, i_out: int, output: str, f_now: list) -> np.ndarray:
    """``output``'s column of a plant's readings, refused (:class:`InputError`, one line) if they are not
    ``shape`` or not finite: a reading gone bad would be fed back into the next current."""
    y = np.asarray(y)
    if y.shape != shape:
        raise InputError(f"plant.advance returned readings of shape {y.shape}; the sweep needs (copies, steps, "
                         f"outputs) = {shape}")
    col = np.asarray(y[:, :, i_out], dtype=float)
    bad = ~np.isfinite(col)
    if bad.any():
        row, k = np.argwhere(bad)[0]
        raise InputError(f"plant returned a non-finite {output} ({col[row, k]}) at {f_now[row]:g} Hz, sample {k} "
                         f"of that stretch (copy {row}): the sweep stops before it sets a current from it")
    return col


@dataclass(frozen=True)
class _SettleRule:
    n_window: np.ndarray
    n_period: np.ndarray
    min_periods: int
    max_samples: int
    tol: float


def _advance_block(b: _Block, f, rule: _SettleRule, dt, target, i_max, response, amp_in, unsettled, reset) -> int:
    """A phase of block ``b`` ended: lock in what it measured and move on (``unsettled[k]`` set where the window
    starts after the longest wait without settling, ``reset[k]`` where the current was set again after a
    pilot). Returns samples added beyond the minimum schedule (adaptive
    settling)."""
    k = b.freqs[b.pos]
    if b.phase == "settle":
        return _settle_period(b, f, rule, dt, target, i_max, response, amp_in, unsettled, reset)
    theta = b.theta0 + 2 * np.pi * f[k] * dt * np.arange(b.filled)
    y = lockin(b.buf[:b.filled], theta)
    b.filled = 0
    if b.phase == "pilot" and b.pilot_tol is None and len(theta) >= 1.5 * rule.n_period[k]:
        # a pilot from rest: its first and last periods agree unless the response is still building up (a
        # lightly damped resonance), whose under-grown gain would set too large a current (measured: 8.4x the
        # target at a 2 %-damped mode, 1.03x with this); then it repeats a period at a time until two agree to
        # the settle rule's tolerance
        p_k = int(rule.n_period[k])
        first, last = lockin(b.buf[:p_k], theta[:p_k]), lockin(b.buf[len(theta) - p_k:len(theta)], theta[-p_k:])
        if abs(last - first) > rule.tol * abs(last) and len(theta) < rule.max_samples:
            b.pilot_tol, b.last, b.settled, b.left = rule.tol, last, len(theta), p_k
            return p_k
    if b.phase == "pilot" and b.pilot_tol is not None:
        b.settled += len(theta)
        agreed = b.last is not None and abs(y - b.last) <= b.pilot_tol * abs(y)
        if not agreed and b.settled < rule.max_samples:
            b.last, b.left = y, int(rule.n_period[k])
            return int(rule.n_period[k])
    if b.phase == "window":
        return _window_done(b, y, rule, target, i_max, response, amp_in)
    _next_current(b, y / b.amp, rule, target, i_max)
    b.resets_left = _PILOT_RESETS
    return 0


#: a gain that asks less current than this for the target amplitude is refused [A]: no coil driver resolves it,
#: and a few decades further the current underflows to zero (a plant's readings not in SI units)
_MIN_CURRENT_A = 1e-12


def _next_current(b: _Block, h: complex, rule: _SettleRule, target, i_max) -> None:
    """Eqs 3.5-3.7: the current at block ``b``'s (next) frequency from the last measured gain ``h``; it settles."""
    b.amp = float(min(target / max(abs(h), 1e-300), i_max))
    if not b.amp >= _MIN_CURRENT_A:
        raise InputError(f"the plant's gain {abs(h):.3g} per A asks {b.amp:.3g} A for the {target:g} target "
                         f"amplitude, under the {_MIN_CURRENT_A:g} A any coil driver resolves: are its readings in "
                         f"SI units?")
    b.phase, b.left, b.settled, b.last, b.filled = "settle", int(rule.n_period[b.freqs[b.pos]]), 0, None, 0


def _window_done(b: _Block, y: complex, rule: _SettleRule, target, i_max, response, amp_in) -> int:
    """The window's lock-in ``y`` is block ``b``'s measurement at its frequency; on to the next."""
    k = b.freqs[b.pos]
    response[k], amp_in[k] = y / b.amp, b.amp
    b.pos += 1
    b.resets_left = 0
    if b.pos == len(b.freqs):
        b.phase, b.filled = "done", 0
        return 0
    _next_current(b, response[k], rule, target, i_max)
    return 0


def _settle_period(b: _Block, f, rule: _SettleRule, dt, target, i_max, response, amp_in, unsettled,
                   reset) -> int:
    """A settling period of block ``b`` ended. The buffer holds it, after the period before it where that one is
    the candidate for the window's first. Returns samples added beyond the minimum schedule."""
    k = b.freqs[b.pos]
    p, n_window = int(rule.n_period[k]), int(rule.n_window[k])
    w = 2 * np.pi * f[k] * dt
    y = lockin(b.buf[b.filled - p:b.filled], b.theta0 + w * np.arange(b.filled - p, b.filled))
    b.settled += p
    agreed = b.last is not None and b.settled >= rule.min_periods * p and abs(y - b.last) <= rule.tol * abs(y)
    timed_out = not agreed and b.settled >= rule.max_samples
    # the schedule counted the minimum; periods beyond it were added as they came
    counted = max(0, b.settled - rule.min_periods * p)
    if timed_out or (not agreed and b.last is not None):
        # the last period is the candidate now: it alone stays in the buffer, with its phase
        b.buf[:p] = b.buf[b.filled - p:b.filled]
        b.theta0 += w * (b.filled - p)
        b.filled = p
    # (at the current limit only downwards: a current it cannot raise leaves the output below the target)
    if (agreed and b.resets_left > 0 and abs(abs(y) / target - 1.0) > _PILOT_AMPLITUDE_TOL
            and (b.amp < i_max or abs(y) > target)):
        # settled after a pilot, but off the target amplitude: set the current from this gain, settle again;
        # everything spent here so far comes on top of the schedule, which counts this frequency afresh
        b.resets_left -= 1
        reset[k] = True
        extra = b.settled - counted
        _next_current(b, y / b.amp, rule, target, i_max)
        return extra
    if timed_out:
        # no settling seen: the window opens at the last period
        unsettled[k] = True
        extra = b.settled + max(n_window - p, 0) - (rule.min_periods - 2) * p - max(n_window, 2 * p) - counted
    elif agreed:
        extra = 0  # the minimum watched, no period beyond it: as scheduled
    else:
        b.last, b.left = y, p
        return p if b.settled >= rule.min_periods * p else 0
    if n_window <= b.filled:
        # a window no longer than what is in hand: its first n_window samples (a one-period window, the
        # candidate), the lock-in of the whole window otherwise
        y_win = lockin(b.buf[:n_window], b.theta0 + w * np.arange(n_window))
        b.filled = 0
        return extra + _window_done(b, y_win, rule, target, i_max, response, amp_in)
    b.phase, b.left = "window", n_window - b.filled
    return extra


def _progress(total: int, dt: float, enabled: bool, desc: str):
    return progress_bar(total=round(total * dt, 3), unit="sim-s", desc=desc, enabled=enabled, leave=False,
                        bar_format="{l_bar}{bar}| {n:.0f}/{total:.0f} sim-s [{elapsed}<{remaining}]")
