"""Iterative learning control of the disturbance current (thesis section 3.3 and Appendix D).

Acceleration ILC (Figure 3-9). Each iteration runs the plant with a feedforward current plus a low-gain
real-time feedback on the acceleration error; the next feedforward is the iteration's whole effort,
smoothed. As the thesis notes, a plain low-gain feedback learns slowly and not at all where the plant's
phase turns it positive (between resonance and anti-resonance of eq 3.14); so the effort is corrected,
before smoothing, by the error seen through an inverse of the plant model (the identified TF or the
twin's linearization), zero-phase and band-limited:

    ff[k+1] = Q ( i[k] + gamma * G_model^-1 e[k] ),   i[k] = ff[k] + K_fb e[k]  (real time)

which converges wherever ``|1 - gamma G / G_model| < 1``, i.e. wherever the model's phase is within 90
degrees of the plant's. X and Y are learnt together through the 2x2 inverse. The last iteration runs the
feedforward alone: that is the open-loop profile written out. Optionally (``model_update_at``), after one
iteration the plant's own response, measured from that iteration's current and output, replaces the model in
a fixed band (:data:`MODEL_UPDATE_BAND_HZ`; :func:`measured_response`), each output's row as far as the currents
explain that output there (its multiple coherence, :func:`measured_coherence`): where the plant is not the model
(a Coulomb bearing shifts a resonance) the update then aims at the plant itself, and where the run's current had
too little power to measure with, the model moves little (by the coherence estimate's floor).

Displacement ILC (Appendix D, Figure D-2). The designed displacement (the reference integrated twice,
high-passed at 1 Hz) is tracked by the real-time controller ``C`` (eq D.1) and ``ff[k+1] = i[k]``
(eq D.2), so ``e[k+1] = e[k] / (1 + C G)`` (eq D.4): the error shrinks where ``|1 + CG| > 1``, below the
critical frequency (216 rad/s in the thesis), and grows above it unless ``Q`` cuts it.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from typing import Callable, Sequence

import numpy as np
from scipy import signal

from sysid.conditioning import taper_window
from sysid.plant import InputError, Plant, index_of
from sysid.progress import progress_bar

#: the learnt current is brought to rest over this long at both ends [s] (a smoothstep, so it starts and ends
#: at zero without a step). Long enough that a record ending with the plant off its rest is let go gently (a
#: 20 ms window lets the run-out's jolt reach 90 % of a record's own peak); a caller puts at least this much rest
#: before and after the record, so that no sample of the record itself is tapered
REST_S = 0.2
#: the acceleration ILC stops once backtracking has cut its learning gain below this share of the given one (four
#: halvings: steps that small no longer move a twin's replay)
MIN_GAIN_SHARE = 1.0 / 16.0

#: where a model update replaces the model by the measured response [Hz]: ramps over the first 1 Hz and the last
#: 5 Hz; above the 1 Hz conditioning corner, below where a record's current has little power to measure with
MODEL_UPDATE_BAND_HZ = (2.0, 40.0)
#: Welch segment of the measured response [s] (1.2 Hz resolution at the twin's 10 kHz)
MODEL_UPDATE_SEGMENT_S = 0.8192

FrfFunction = Callable[[np.ndarray], np.ndarray]  # f_hz (n,) -> (n, n_out, n_in) complex


@dataclass
class ILCResult:
    """Outcome of an ILC run. Errors are RMS over the profile, all axes together."""

    current_a: np.ndarray  # (n, n_axes): the open-loop profile
    output: np.ndarray  # (n, n_axes): the plant's open-loop response to it, relative to rest
    reference: np.ndarray  # (n, n_axes)
    rms_error: list[float]  # per iteration, reference units (the last one is the open-loop check)
    rms_error_axes: list[list[float]]
    saturation_fraction: float
    extra: dict = field(default_factory=dict)


def saturation_share(current_a: np.ndarray, low_a, high_a) -> float:
    """Share of the samples of ``current_a`` ``(n, axes)`` [A] with some axis at its limit (``low_a`` /
    ``high_a`` per axis [A])."""
    cur = np.asarray(current_a, dtype=float)
    return float(np.mean(np.any((cur <= low_a) | (cur >= high_a), axis=1)))


def _band_weights(f_hz: np.ndarray, band_hz: tuple[float, float]) -> np.ndarray:
    """Zero-phase band-pass magnitude: squared 2nd-order Butterworth high-pass (gentle: the current
    that holds a displacement has content down to DC) times squared 4th-order low-pass."""
    lo, hi = band_hz
    with np.errstate(divide="ignore"):
        hp = 1.0 / (1.0 + (lo / np.maximum(f_hz, 1e-12)) ** 4)
    lp = 1.0 / (1.0 + (f_hz / hi) ** 8)
    return hp * lp


def pseudo_inverse(G: np.ndarray) -> np.ndarray:
    """``np.linalg.pinv`` of each square matrix of ``G`` (..., n, n): the LU inverse where the matrix is regular
    (as accurate, to about its condition number times the machine epsilon, and ~4x cheaper than the SVD on the
    ILC's 10^5-10^6 frequency bins), the SVD's pseudo-inverse where ``|det G| <= 1e-12 ||G||_F^n`` (for n = 2 a
    condition number above ~10^11; singular and zero matrices)."""
    out = np.zeros_like(G)
    n = G.shape[-1]
    regular = np.abs(np.linalg.det(G)) > 1e-12 * np.linalg.norm(G, axis=(-2, -1)) ** n
    out[regular] = np.linalg.inv(G[regular])
    out[~regular] = np.linalg.pinv(G[~regular])
    return out


def _spectra(current_a: np.ndarray, output: np.ndarray, dt: float, segment_s: float):
    """Welch spectra of one run, shared by :func:`measured_response` and :func:`measured_coherence`: frequencies
    [Hz], ``S_yu`` (f, out, in), the pseudo-inverse of ``S_uu`` (f, in, in) and the outputs' auto-spectra (f, out)."""
    u, y = np.asarray(current_a, dtype=float), np.asarray(output, dtype=float)
    nper = _segment(len(u), dt, segment_s)
    # scipy's csd(a, b) averages conj(A) B, here broadcast over every pair: [i, j] = E[B_i conj(A_j)]
    fe, syu = signal.csd(u.T[None], y.T[:, None], fs=1.0 / dt, nperseg=nper)  # S_yu (out, in, f)
    suu = signal.csd(u.T[None], u.T[:, None], fs=1.0 / dt, nperseg=nper)[1]  # S_uu (in, in, f)
    syy = signal.csd(y.T, y.T, fs=1.0 / dt, nperseg=nper)[1].real  # S_yy_ii (out, f)
    return fe, np.moveaxis(syu, -1, 0), pseudo_inverse(np.moveaxis(suu, -1, 0)), syy.T


def _segment(n: int, dt: float, segment_s: float) -> int:
    """Welch segment [samples]: the power of two nearest ``segment_s``, shorter where ``n`` samples would give fewer
    than four half-overlapping segments (one alone makes S_uu of rank 1 for two inputs)."""
    return int(min(2 ** round(np.log2(segment_s / dt)), 2 ** np.floor(np.log2(n / 2.5))))


def _response(spectra, f_hz: np.ndarray) -> np.ndarray:
    """The H1 estimate ``S_yu S_uu^-1`` of :func:`_spectra`, interpolated onto ``f_hz`` [Hz] (f, out, in)."""
    fe, syu, suu_inv, _ = spectra
    h = syu @ suu_inv
    flat = h.reshape(len(fe), -1)
    f = np.asarray(f_hz, dtype=float)
    out = np.stack([np.interp(f, fe, c.real) + 1j * np.interp(f, fe, c.imag) for c in flat.T], axis=-1)
    return out.reshape((len(f),) + h.shape[1:])


def _coherence(spectra, f_hz: np.ndarray) -> np.ndarray:
    """Each output's multiple coherence of :func:`_spectra`, interpolated onto ``f_hz`` [Hz] (f, out)."""
    fe, syu, suu_inv, syy = spectra
    explained = np.einsum("fij,fjk,fik->fi", syu, suu_inv, syu.conj()).real
    coh = np.clip(explained / np.maximum(syy, 1e-300), 0.0, 1.0)
    f = np.asarray(f_hz, dtype=float)
    return np.stack([np.interp(f, fe, coh[:, i]) for i in range(coh.shape[1])], axis=-1)


def measured_coherence(current_a: np.ndarray, output: np.ndarray, dt: float, f_hz: np.ndarray,
                       segment_s: float = MODEL_UPDATE_SEGMENT_S) -> np.ndarray:
    """Multiple coherence ``(len(f_hz), n_out)`` of each output with all the inputs, from the Welch cross-spectra of
    :func:`measured_response` (the same segments): ``(S_yu S_uu^-1 S_uy)_ii / S_yy_ii`` in [0, 1], the share of the
    output's power the inputs explain linearly, interpolated onto ``f_hz`` [Hz]. Not bias-corrected: with no linear
    relation at all it reads about inputs / segments (about 0.3 for two currents on a 4.5 s run, 0.1 on 10 s); as
    the model update's weight the corrected estimate did a little worse on every reference tried."""
    return _coherence(_spectra(current_a, output, dt, segment_s), f_hz)


def measured_response(current_a: np.ndarray, output: np.ndarray, dt: float, f_hz: np.ndarray,
                      segment_s: float = MODEL_UPDATE_SEGMENT_S) -> np.ndarray:
    """The plant's response ``(len(f_hz), n_out, n_in)`` [output unit / A] measured from one run: ``current_a``
    ``(n, n_in)`` and ``output`` ``(n, n_out)`` at ``dt`` [s], the H1 estimate ``S_yu S_uu^-1`` from Welch
    cross-spectra (``scipy.signal.csd``; segments of the power of two of samples nearest ``segment_s``, shorter
    where the run would give fewer than four), interpolated onto ``f_hz`` [Hz]."""
    return _response(_spectra(current_a, output, dt, segment_s), f_hz)


def _update_weight(f_hz: np.ndarray, band_hz: tuple[float, float] = MODEL_UPDATE_BAND_HZ) -> np.ndarray:
    """0 outside ``band_hz``, 1 inside it past a 1 Hz ramp at its lower end and a 5 Hz ramp at its upper end."""
    lo, hi = band_hz
    return np.clip(f_hz - lo, 0.0, 1.0) * np.clip((hi - f_hz) / 5.0, 0.0, 1.0)


def _rest(plant: Plant, out_idx: list[int]) -> np.ndarray:
    plant.reset(1)
    r = plant.advance(np.zeros((1, 1, len(plant.inputs))))[0, 0, out_idx]
    plant.reset(1)
    return r


def _run(plant: Plant, ff: np.ndarray, in_idx, out_idx, rest, reference, feedback) -> tuple[np.ndarray, np.ndarray]:
    """One pass from rest: ``ff`` (n, n_axes) plus ``feedback(e_prev) -> current`` per sample (or None).

    The feedback acts on the previous sample's error: the plant returns a reading together with the
    sample it was taken at, so the loop has the one-sample delay of the FPGA.
    Returns (applied current, output relative to rest).
    """
    n, n_ax = ff.shape
    lo, hi = plant.input_limits[in_idx, 0], plant.input_limits[in_idx, 1]
    plant.reset(1)
    if feedback is None:
        u = np.zeros((1, n, len(plant.inputs)))
        u[0][:, in_idx] = np.clip(ff, lo, hi)
        y = plant.advance(u)[0][:, out_idx] - rest
        return u[0][:, in_idx], y
    applied = np.zeros((n, n_ax))
    y = np.zeros((n, n_ax))
    u = np.zeros((1, 1, len(plant.inputs)))
    e_prev = np.zeros(n_ax)
    for k in range(n):
        cur = np.clip(ff[k] + feedback(e_prev), lo, hi)
        u[0, 0, in_idx] = cur
        y[k] = plant.advance(u)[0, 0, out_idx] - rest
        applied[k] = cur
        e_prev = reference[k] - y[k]
    return applied, y


def _record(e: np.ndarray, errors: list, errors_axes: list, bar, unit: str) -> None:
    """Append one iteration's RMS error (all axes, and per axis) and show it on the bar in ``unit``."""
    errors.append(float(np.sqrt(np.mean(e**2))))
    errors_axes.append([float(v) for v in np.sqrt(np.mean(e**2, axis=0))])
    bar.update(1)
    bar.set_postfix(rms=f"{errors[-1]:.3g} {unit}")


def _progress(total: int, desc: str, enabled: bool):
    return progress_bar(total=total, desc=desc, unit="it", enabled=enabled, leave=False)


def _check(plant: Plant, reference: np.ndarray, inputs: Sequence[str], outputs: Sequence[str]):
    ref = np.asarray(reference, dtype=float)
    if ref.ndim == 1:
        ref = ref[:, None]
    if ref.ndim != 2 or ref.shape[1] != len(inputs) or len(outputs) != len(inputs):
        raise InputError(f"reference has {ref.shape[1] if ref.ndim == 2 else '?'} axes; inputs {len(inputs)}, "
                         f"outputs {len(outputs)} must match")
    if ref.shape[0] < 16 or not np.all(np.isfinite(ref)):
        raise InputError("reference must have >= 16 finite samples")
    return ref, [index_of(plant.inputs, n, "input") for n in inputs], [index_of(plant.outputs, n, "output")
                                                                        for n in outputs]


def acceleration_ilc(plant: Plant, reference: np.ndarray, *, inputs: Sequence[str], outputs: Sequence[str],
                     model_frf: FrfFunction, iterations: int = 8, learning_gain: float = 0.8,
                     feedback_gain: float = 0.0, band_hz: tuple[float, float] = (0.1, 150.0),
                     rest_s: float = REST_S, patience: int = 2, model_update_at: int | None = None,
                     model_update_check: Callable[[np.ndarray], str | None] | None = None,
                     meets: Callable[[np.ndarray], bool] | None = None, progress: bool = True) -> ILCResult:
    """Learn the open-loop current that makes the plant's acceleration follow ``reference``.

    Parameters
    ----------
    plant : Plant
    reference : ndarray
        ``(n, n_axes)`` reference at the plant's sample period [m/s^2].
    inputs, outputs : sequence of str
        Disturbance currents and the matching acceleration readings, one per axis.
    model_frf : callable
        ``f_hz -> (len(f), n_axes, n_axes)`` model of acceleration / current [m/s^2/A].
    iterations : int
        Learning iterations (each followed by an update); one more open-loop run checks the result (one per
        candidate with ``meets``, below, until one meets the targets).
    learning_gain : float
        ``gamma`` in (0, 2): 1 inverts the model fully each iteration.
    feedback_gain : float
        Real-time acceleration feedback [A per m/s^2]; low or 0 (a high gain rings, as the thesis found).
    band_hz : (float, float)
        Pass band of the smoothing ``Q`` [Hz].
    rest_s : float
        The feedforward is windowed to rest over this long at both ends [s] (0: no window), so the learnt
        current starts and ends at zero.
    patience : int
        Iterations in a row that may fail to improve on the best before learning goes back to it with half the
        step (Notes).
    model_update_at : int, optional
        After this iteration's run (1 <= it < ``iterations``), the model is replaced in
        :data:`MODEL_UPDATE_BAND_HZ` by the response :func:`measured_response` measures from that run's current
        and output, weighted per output and frequency by :func:`measured_coherence`; None (the default) keeps the
        model.
    model_update_check : callable, optional
        ``current (n, n_axes) [A] -> reason or None``, called with that run's applied current before the update: a
        reason (where the run left the range the model stands for, say) keeps the model, and is reported as
        ``extra["model_update_skipped"]``.
    meets : callable, optional
        ``output (n, n_axes) -> bool``: whether an iteration's output meets the caller's targets (a replay's
        band-limited error and peak, say, where the learning minimises the full-band RMS error). The iteration
        kept is then the lowest-error one whose own run and whose open-loop check both meet them, or the
        lowest-error one if none does; learning itself goes on from the lowest-error one either way
        (``extra["lowest_error_iteration"]``; ``extra["best_iteration"]`` is the one kept). None: the
        lowest-error one.

    Notes
    -----
    Where the plant is the model the error falls every iteration. Where it is not (a Coulomb bearing's
    stick-slip, a record beyond the linear range, the model's phase error near the top of the band) it can rise:
    for one iteration on the way down (the full step from there still converges), or for good. So after
    ``patience`` iterations in a row that do not improve on the best, learning goes back to the best iterate and
    takes its step again with half the learning gain (a backtracking line search); smaller steps from the best
    go on lowering the error where full ones no longer do. Learning ends after ``iterations``, or once the gain
    is below :data:`MIN_GAIN_SHARE` of ``learning_gain``.
    """
    ref, in_idx, out_idx = _check(plant, reference, inputs, outputs)
    if iterations < 1 or not 0 < learning_gain < 2 or feedback_gain < 0:
        raise InputError("ILC needs iterations >= 1, 0 < learning gain < 2 and feedback gain >= 0")
    if patience < 1:
        raise InputError(f"ILC patience {patience} must be >= 1 iteration")
    if model_update_at is not None and not 1 <= model_update_at < iterations:
        raise InputError(f"ILC model update after iteration {model_update_at} must be within 1 .. {iterations - 1}")
    n, n_ax = ref.shape
    dt = plant.dt
    if not (np.isfinite(rest_s) and 0 <= rest_s <= n * dt / 4):
        raise InputError(f"ILC rest window {rest_s} s must be in [0, a quarter of the {n * dt:g} s reference]")
    rest_window = taper_window(n, rest_s / dt)[:, None] if rest_s > 0 else np.ones((n, 1))
    # the learning filter is zero-phase and its low-frequency inverse long: pad past its tails (a few time
    # constants of the pass band's lower corner), so that no update wraps around from the end to the start
    pad = int(2 ** np.ceil(np.log2(n + 4.0 / (band_hz[0] * dt))))
    f = np.fft.rfftfreq(pad, dt)
    q = _band_weights(f, band_hz)
    G = np.asarray(model_frf(f), dtype=complex).reshape(len(f), n_ax, n_ax)
    L = np.zeros_like(G)
    on = q > 1e-9
    L[on] = pseudo_inverse(G[on])

    def learn(sig: np.ndarray, err: np.ndarray, gain: float) -> np.ndarray:
        S = np.fft.rfft(sig, pad, axis=0)
        E = np.fft.rfft(err, pad, axis=0)
        S = q[:, None] * (S + gain * np.einsum("fij,fj->fi", L, E))
        return np.fft.irfft(S, pad, axis=0)[:n]

    rest = _rest(plant, out_idx)
    fb = (lambda e: feedback_gain * e) if feedback_gain > 0 else None
    gain = learning_gain
    ff = learn(np.zeros_like(ref), ref, gain)  # iteration 0 starts from the model's inverse
    lo, hi = plant.input_limits[in_idx, 0], plant.input_limits[in_idx, 1]
    errors, errors_axes = [], []
    best = None  # (rms error, feedforward, applied current, error, iteration) of the best iteration so far
    met = []  # (rms error, feedforward, iteration) of each iteration whose own run ``meets`` the caller's targets
    updated = None  # the iteration after which the model was updated
    skipped = None  # why it was not, when the check said so
    stalled = 0  # iterations in a row that did not improve on the best
    bar = _progress(iterations + 1, "acceleration ILC", progress)
    try:
        for k in range(iterations + 1):
            stop = gain < MIN_GAIN_SHARE * learning_gain
            last = k == iterations or stop
            if last:
                chosen, applied, y = _kept(plant, met, best, rest_window, meets, in_idx, out_idx, rest, ref)
            else:
                applied, y = _run(plant, ff, in_idx, out_idx, rest, ref, fb)
            e = ref - y
            _record(e, errors, errors_axes, bar, "m/s^2")
            if last:
                if stop and k < iterations:  # said on the bar's last line, which would read as cut short
                    bar.set_postfix_str(f"rms={errors[-1]:.3g} m/s^2; no smaller step improved on iteration "
                                        f"{best[4]}")
                break
            if k == model_update_at:  # the plant as this run measures it, in the update's band
                skipped = model_update_check(applied) if model_update_check is not None else None
                if skipped is None:
                    # each output's row moves to the measurement as far as that output is explained by the
                    # currents (its multiple coherence): where the run's current had little power, it moves little
                    spectra = _spectra(applied, y, dt, MODEL_UPDATE_SEGMENT_S)
                    w = _update_weight(f)[:, None, None] * _coherence(spectra, f)[:, :, None]
                    G = (1.0 - w) * G + w * _response(spectra, f)
                    L[on] = pseudo_inverse(G[on])
                    updated = k
            if meets is not None and meets(y):
                met.append((errors[-1], ff, k))
            if best is None or errors[-1] < best[0]:
                best, stalled = (errors[-1], ff, applied, e, k), 0
                ff = learn(applied, e, gain)
            elif stalled + 1 < patience:  # the rise may be transient: go on with the full step from here
                stalled += 1
                ff = learn(applied, e, gain)
            else:  # back to the best, with half the step
                gain, stalled = gain / 2, 0
                ff = learn(best[2], best[3], gain)
    finally:
        bar.close()
    ff = np.clip(rest_window * chosen[1], lo, hi)
    return ILCResult(ff, y, ref, errors, errors_axes, saturation_share(ff, lo, hi),
                     {"method": "acceleration", "learning_gain": learning_gain, "feedback_gain": feedback_gain,
                      "band_hz": list(band_hz), "best_iteration": chosen[2], "lowest_error_iteration": best[4],
                      "kept_for_targets": chosen[2] != best[4],
                      "rest_s": rest_s,
                      "final_learning_gain": gain, "stopped_early": bool(stop and k < iterations),
                      "model_update_iteration": updated, "model_update_skipped": skipped})


def _kept(plant: Plant, met: list, best: tuple, rest_window: np.ndarray, meets, in_idx, out_idx, rest, ref):
    """The acceleration ILC's open-loop check: the kept feedforward brought to rest at both ends and run without
    feedback (Q keeps the fixed point a hair off the optimum, so the kept one is an iteration's, not a limit).
    Kept is the lowest-error iteration whose own run met the caller's targets (``met``) and whose check meets them
    too; where none does, the lowest-error iteration (``best``). Returns ``((rms error, feedforward, iteration),
    applied current, output)`` of the check."""
    lowest = None  # the lowest-error iteration's check, where it was run as a candidate
    for cand in sorted(met, key=lambda c: c[0]):
        applied, y = _run(plant, rest_window * cand[1], in_idx, out_idx, rest, ref, None)
        if meets(y):
            return cand, applied, y
        if cand[2] == best[4]:
            lowest = applied, y
    if lowest is None:
        lowest = _run(plant, rest_window * best[1], in_idx, out_idx, rest, ref, None)
    return (best[0], best[1], best[4]), *lowest


def convergence(f_hz: np.ndarray, loop_gain: np.ndarray) -> dict:
    """The D.4 convergence test: where ``|1 / (1 + CG)| < 1``.

    Parameters
    ----------
    f_hz : ndarray
        Increasing frequencies [Hz].
    loop_gain : ndarray
        ``C(jw) G(jw)`` on them.

    Returns
    -------
    dict
        ``critical_rad_s``: the first frequency at which ``CG`` enters the unit circle around -1
        (the error stops shrinking), ``crossings_rad_s``: every entry and exit, ``converges``: mask.
    """
    m = np.abs(1.0 + np.asarray(loop_gain))
    ok = m > 1.0
    idx = np.where(ok[:-1] != ok[1:])[0]
    w = 2 * np.pi * np.asarray(f_hz)
    # linear interpolation of the crossing of |1 + CG| = 1
    cross = [float(w[i] + (1.0 - m[i]) * (w[i + 1] - w[i]) / (m[i + 1] - m[i])) for i in idx]
    entries = [c for c, i in zip(cross, idx) if ok[i] and not ok[i + 1]]
    return {"critical_rad_s": entries[0] if entries else None, "crossings_rad_s": cross, "converges": ok}


def displacement_ilc(plant: Plant, reference_m: np.ndarray, *, inputs: Sequence[str], outputs: Sequence[str],
                     controller_step: Callable[[], Callable[[np.ndarray], np.ndarray]], iterations: int = 3,
                     lowpass_hz: float | None = None, progress: bool = True) -> ILCResult:
    """Appendix D: track a displacement profile with a real-time controller and ``ff[k+1] = i[k]``.

    Parameters
    ----------
    plant : Plant
    reference_m : ndarray
        ``(n, n_axes)`` designed hand-unit displacement [m].
    inputs, outputs : sequence of str
        Disturbance currents and the matching encoder readings.
    controller_step : callable
        Returns a fresh controller for one iteration: ``e [m] (n_axes,) -> current [A] (n_axes,)``, one
        call per sample (eq D.1 discretized, typically).
    iterations : int
        Learning iterations (3 in the thesis); one more open-loop run checks the result.
    lowpass_hz : float, optional
        Zero-phase low-pass ``Q`` on the learnt feedforward (none in the thesis).
    """
    ref, in_idx, out_idx = _check(plant, reference_m, inputs, outputs)
    if iterations < 1:
        raise InputError("ILC needs iterations >= 1")
    n, n_ax = ref.shape
    rest = _rest(plant, out_idx)
    ff = np.zeros_like(ref)
    errors, errors_axes = [], []
    bar = _progress(iterations + 1, "displacement ILC", progress)
    try:
        for k in range(iterations + 1):
            last = k == iterations
            applied, y = _run(plant, ff, in_idx, out_idx, rest, ref, None if last else controller_step())
            e = ref - y
            _record(e, errors, errors_axes, bar, "m")
            if last:
                break
            ff = applied  # eq D.2: ff[k+1] = i[k] = ff[k] + C e[k]
            if lowpass_hz:
                sos = signal.butter(4, lowpass_hz, fs=1.0 / plant.dt, output="sos")
                ff = signal.sosfiltfilt(sos, ff, axis=0)
    finally:
        bar.close()
    lo, hi = plant.input_limits[in_idx, 0], plant.input_limits[in_idx, 1]
    return ILCResult(np.clip(ff, lo, hi), y, ref, errors, errors_axes, saturation_share(ff, lo, hi),
                     {"method": "displacement", "lowpass_hz": lowpass_hz})
