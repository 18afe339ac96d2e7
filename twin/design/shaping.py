"""Train a :class:`controllers.shaped_dobc.CancellationFilter` on the twin: the best causal filter of its
family for the FOUP peak, by a linear program.

The loop is linear apart from the end stops, the current limit and the bearing friction, and the filter's
output is linear in its coefficients ``theta``: around a twin run with coefficients ``theta_i``,

    y(theta) = y_run + R (theta - theta_i),      y = FOUP acceleration, stroke, current per axis,

where column j of ``R`` is the response of the twin's frictionless linearization -- with the magnet's PD
centring loop closed, one sample of delay -- to the feed-forward current ``-basis_j(d) / gear`` of one
axis, ``basis_j(d)`` the filter's j-th basis signal of the disturbance estimate ``d`` the run recorded. The
LP (HiGHS, :func:`scipy.optimize.linprog`) then minimises ``t`` with

    |a_FOUP(theta)| <= t * open-loop peak    every LP sample, axis and training reference
    |stroke(theta)| <= stroke_share * stroke,  |current(theta)| <= current_share * limit,

(``worst_weight < 1`` blends in the mean over references of each one's worst share), and the next iteration
reruns the twin with the new ``theta`` (the estimate ``d`` depends a little on the
control through the observer's nominal model; two iterations settle it, measured). The LP's optimum is the
training references' worst FOUP peak as a share of its open loop, predicted; the reruns report the twin's.
"""
from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
from scipy.optimize import linprog
from scipy.signal import lfilter

from controllers.dobc import DoublePI, state_space
from controllers.shaped_dobc import CancellationFilter
from sysid.progress import progress_bar
from twin import names
from twin.actuator import scene_actuator
from twin.closed_loop import run
from twin.design.tuning import SHAPED_TUNING, twin_shaped_dobc
from twin.errors import InputError
from twin.linearize import linearize_frictionless
from twin.metrics import reduction
from twin.scenes import has_foup

#: LP sample: every 20th 10 kHz sample (2 ms; the FOUP's content is below ~50 Hz)
LP_DECIMATION = 20
#: the filter family the shipped filter was trained with
DEFAULT_POLES_HZ = (8.0,)
DEFAULT_SIZES = (16,)
#: share of the stroke / current limit the LP may plan to use (the stroke governor keeps the last 0.5 mm free)
STROKE_SHARE = 0.75
CURRENT_SHARE = 0.9
#: bound on each coefficient (keeps the LP bounded when a basis signal is ~0 on the training data)
THETA_BOUND = 5.0
#: the synthetic references the shipped filter was trained on (judge it on others: 0-99 never were)
SHAPING_SEEDS = tuple(range(100, 107))
#: the longest preview :func:`preview_study` asks the LP about [s]
MAX_PREVIEW_S = 0.5


class FeedforwardResponse:
    """The twin's frictionless linearization with each axis' PD centring closed (one sample late, as the
    loop reads its encoders), from a feed-forward coil current per axis [A] to ``outputs`` (FOUP
    acceleration [m/s^2], stroke [m], coil current [A] per axis), diagonalized: each mode is a first-order
    recursion run by :func:`scipy.signal.lfilter`."""

    def __init__(self, model, axes: str, centring_gains):
        lin = linearize_frictionless(model)
        dt = lin.dt
        na = len(axes)
        acts = [lin.actuators.index(names.control(a)) for a in axes]
        rows_mm = [lin.sensor_rows[names.moving_mass_pos(a)].start for a in axes]
        rows_f = [lin.sensor_rows[names.FOUP_ACC].start + names.component(a) for a in axes]
        A, B, C, D = lin.A, lin.B[:, acts], lin.C, lin.D[:, acts]
        Ac, Bc, Cc, Dc = state_space(DoublePI(dt, 1, centring_gains))
        markov = [Dc[0, 0]] + [(Cc @ np.linalg.matrix_power(Ac, k) @ Bc[:, 0])[0] for k in range(len(Ac))]
        if np.max(np.abs(markov)) > 0:
            raise ValueError("the centring law must not read the hand unit (kp_hu = ki_hu = 0)")
        bc, dc = Bc[:, 1], float(Dc[0, 1])
        nx, nc = len(A), len(Ac)
        n = nx + na + na * nc  # plant, the delayed stroke readings, one centring law per axis
        ci = np.zeros((na, n))  # current = ci X + feed-forward
        Acl = np.zeros((n, n))
        for a in range(na):
            ctl = slice(nx + na + a * nc, nx + na + (a + 1) * nc)
            ci[a, nx + a] = dc
            ci[a, ctl] = Cc[0]
            Acl[ctl, ctl] = Ac
            Acl[ctl, nx + a] = bc
        Acl[:nx, :nx] = A
        Acl[:nx] += B @ ci
        Acl[nx:nx + na, :nx] = C[rows_mm]
        Bcl = np.zeros((n, na))
        Bcl[:nx] = B
        pad = np.zeros((na, n - nx))
        cf = np.hstack([C[rows_f], pad]) + D[rows_f] @ ci
        self.C = np.vstack([cf, np.hstack([C[rows_mm], pad]), ci])
        self.D = np.vstack([D[rows_f], np.zeros((na, na)), np.eye(na)])
        lam, V = np.linalg.eig(Acl)
        if np.max(np.abs(lam)) > 1 + 1e-9:
            raise ValueError("the centring loop is unstable on the twin's linearization "
                             f"(|z| = {np.abs(lam).max():.6f})")
        keep = np.imag(lam) >= 0
        self.lam = lam[keep]
        self.weight = np.where(np.abs(np.imag(self.lam)) < 1e-12, 1.0, 2.0)  # a pair counts twice (real part)
        self.bm = np.linalg.solve(V, Bcl)[keep]
        self.cm = (self.C @ V)[:, keep]
        self.axes, self.dt = axes, dt

    def simulate(self, u: np.ndarray) -> np.ndarray:
        """``u`` (n, axes, K): K feed-forward current signals [A] -> (n, 3 axes, K) outputs, from rest."""
        y = np.einsum("oi,nik->nok", self.D, u)
        for lam, w, b, c in zip(self.lam, self.weight, self.bm, self.cm.T):
            drive = np.einsum("i,nik->nk", b, u)
            z = lfilter([0.0, 1.0], [1.0, -lam], drive, axis=0)
            y += w * np.real(z[:, None, :] * c[None, :, None])
        return y


def open_loop_peaks(model, disturbance_a: np.ndarray, axes: str) -> np.ndarray:
    """FOUP acceleration peak per axis [m/s^2] of the twin's open loop on ``disturbance_a``."""
    return np.abs(run(model, disturbance_a, None, axes=axes).foup_acc).max(axis=0)


@dataclass
class Block:
    """One training reference around one twin run: outputs ``y`` (LP samples, 3 axes) of the run with
    ``theta``, their sensitivity ``R`` (LP samples, 3 axes, axes, coefficients), the open-loop FOUP peaks."""

    name: str
    theta: np.ndarray
    y: np.ndarray
    R: np.ndarray
    open_peak: np.ndarray
    reduction: np.ndarray  # the twin run's FOUP peak reduction per axis
    end_stop_hits: int


def block(model, disturbance_a: np.ndarray, make_controller, theta: np.ndarray, response: FeedforwardResponse,
          open_peak: np.ndarray, name: str = "", preview_s: tuple[float, ...] = ()) -> Block:
    """Run the twin with ``make_controller(theta)`` (a :class:`~controllers.shaped_dobc.ShapedDOBC`) on
    ``disturbance_a`` and linearize the outputs in ``theta`` around the run (module docstring).

    ``preview_s`` [s]: also the basis of the estimate advanced by each of these (a non-causal filter, for
    :func:`preview_study` only: the columns after the causal ones, ``theta`` zero there)."""
    ctl = make_controller(theta)
    ctl.record(len(disturbance_a))
    r = run(model, disturbance_a, ctl, axes=response.axes)
    return _linearized(r, ctl, theta, response, open_peak, name, preview_s)


def _linearized(r, ctl, theta: np.ndarray, response: FeedforwardResponse, open_peak: np.ndarray, name: str,
                preview_s: tuple[float, ...]) -> Block:
    """:func:`block` of a finished run ``r`` of ``ctl`` (which recorded its disturbance estimate)."""
    d = ctl.disturbance_log
    na, nc = len(response.axes), ctl.shaping.n_coefficients
    shifts = [0] + [int(round(p / ctl.dt)) for p in preview_s]
    nb = nc * len(shifts)
    k = np.arange(0, len(d), LP_DECIMATION)
    R = np.zeros((len(k), 3 * na, na, nb))
    for a in range(na):
        u = np.zeros((len(d), na, nb))
        for j, n in enumerate(shifts):
            ahead = np.concatenate([d[n:, a], np.zeros(n)])
            u[:, a, j * nc:(j + 1) * nc] = -ctl.shaping.basis_signals(ahead) / ctl.hu_force_per_amp
        R[:, :, a, :] = response.simulate(u)[k]
    theta = np.concatenate([np.asarray(theta, dtype=float), np.zeros((na, nb - nc))], axis=1)
    y = np.column_stack([r.foup_acc, r.moving_mass, r.control_current])[k]
    return Block(name, np.array(theta, dtype=float), y, R, np.asarray(open_peak, dtype=float),
                 reduction(open_peak, np.abs(r.foup_acc).max(axis=0)), r.end_stop_hits)


@dataclass
class Solution:
    theta: np.ndarray
    predicted_peak_share: float  # the LP's t: worst FOUP peak / open-loop peak over the blocks
    solve_s: float
    shape: tuple[int, int]
    predicted_mean_share: float = float("nan")  # mean over the blocks of each one's worst share


def solve(blocks: list[Block], stroke_m: float, current_limit_a: float, *, stroke_share: float = STROKE_SHARE,
          current_share: float = CURRENT_SHARE, theta_bound: float = THETA_BOUND,
          worst_weight: float = 1.0) -> Solution:
    """The LP of the module docstring over ``blocks``, minimising ``worst_weight * t + (1 - worst_weight) *
    mean_r t_r``: ``t_r`` the worst FOUP peak share of reference r (over its axes), ``t`` the worst over all."""
    na, nb = blocks[0].R.shape[2], blocks[0].R.shape[3]
    nth = na * nb
    nr = len(blocks)
    nv = nth + 1 + nr  # theta, t, t_r
    rows, rhs = [], []
    for r, bl in enumerate(blocks):
        Rf = bl.R.reshape(len(bl.R), 3 * na, nth)
        y0 = bl.y - np.einsum("kon,n->ko", Rf, bl.theta.reshape(-1))  # the linear model's outputs at theta = 0
        for o in range(3 * na):
            M = Rf[:, o]
            cols = np.zeros((len(M), 1 + nr))
            if o < na:  # |y0 + M theta| / open <= t_r
                s = 1.0 / bl.open_peak[o]
                cols[:, 1 + r] = -1.0
                rows += [np.hstack([M * s, cols]), np.hstack([-M * s, cols])]
                rhs += [-y0[:, o] * s, y0[:, o] * s]
            else:
                lim = stroke_share * stroke_m if o < 2 * na else current_share * current_limit_a
                rows += [np.hstack([M, cols]), np.hstack([-M, cols])]
                rhs += [lim - y0[:, o], lim + y0[:, o]]
        link = np.zeros((1, nv))  # t_r <= t
        link[0, nth], link[0, nth + 1 + r] = -1.0, 1.0
        rows.append(link)
        rhs.append(np.zeros(1))
    A_ub, b_ub = np.vstack(rows), np.concatenate(rhs)
    c = np.zeros(nv)
    c[nth] = worst_weight
    c[nth + 1:] = (1.0 - worst_weight) / nr
    t0 = time.perf_counter()
    res = linprog(c, A_ub=A_ub, b_ub=b_ub, bounds=[(-theta_bound, theta_bound)] * nth + [(0, None)] * (1 + nr),
                  method="highs")
    if res.status != 0:
        raise RuntimeError(f"shaping LP failed: {res.message}")
    return Solution(res.x[:nth].reshape(na, nb), float(res.x[nth]), time.perf_counter() - t0, A_ub.shape,
                    float(np.mean(res.x[nth + 1:])))


@dataclass
class Training:
    """The trained filter and how it got there: per iteration the LP's predicted worst share and the twin's
    reductions on each training reference with that iteration's filter."""

    shaping: CancellationFilter
    history: list = field(default_factory=list)
    open_peaks: dict = field(default_factory=dict)  # name -> open-loop FOUP peak per axis [m/s^2]

    def report(self) -> dict:
        return {"filter": self.shaping.to_dict(), "iterations": self.history}


def train(model, disturbances: dict[str, np.ndarray], *, axes: str, tuning=None, pole_hz=DEFAULT_POLES_HZ,
          sizes=DEFAULT_SIZES, iterations: int = 2, stroke_share: float = STROKE_SHARE,
          current_share: float = CURRENT_SHARE, worst_weight: float = 1.0, progress: bool = True) -> Training:
    """Train a filter on ``disturbances`` (name -> disturbance current (n, axes) [A]) for ``model``.

    Iteration 0 runs the twin with the filter at zero (centring only) to record the disturbance estimate;
    each of ``iterations`` more reruns with the last LP's filter and solves again around it.
    """
    if not disturbances:
        raise InputError("shaping needs at least one training disturbance")
    if iterations < 0:
        raise InputError(f"shaping iterations {iterations} must be >= 0")
    if not (0 < stroke_share <= 1 and 0 < current_share <= 1):
        raise InputError(f"stroke share {stroke_share} and current share {current_share} must be in (0, 1]")
    if not 0 <= worst_weight <= 1:
        raise InputError(f"shaping worst_weight {worst_weight} must be in [0, 1]")
    if not has_foup(model):
        raise InputError("shaping needs a scene with a FOUP (its foup_acc sensor is what the LP minimises)")
    tuning = SHAPED_TUNING if tuning is None else tuning
    dt = float(model.opt.timestep)
    zero = CancellationFilter(np.zeros((len(axes), 1 + sum(sizes))), tuple(pole_hz), tuple(sizes), dt)
    act = scene_actuator(model, axes[0])
    response = FeedforwardResponse(model, axes, tuning.gains(0.0))

    def make(theta):
        # the LP linearizes the twin's outputs in theta and keeps the stroke itself: the law it plans is linear,
        # without the authority gain the shipped controller adds
        return twin_shaped_dobc(model, axes, CancellationFilter(theta, zero.pole_hz, zero.sizes, dt), tuning=tuning,
                                authority=None)

    bar = progress_bar(total=len(disturbances) * (iterations + 2), desc="shaping", unit="run", enabled=progress)
    opens = {}
    for name, cur in disturbances.items():
        opens[name] = open_loop_peaks(model, cur, axes)
        bar.update()
    theta, history = zero.theta, []
    for it in range(iterations + 1):
        blocks = []
        for name, cur in disturbances.items():
            blocks.append(block(model, cur, make, theta, response, opens[name], name))
            bar.update()
        sol = solve(blocks, act["stroke_m"], act["current_limit_a"], stroke_share=stroke_share,
                    current_share=current_share, worst_weight=worst_weight)
        history.append({"iteration": it, "twin_reduction_before": {b.name: b.reduction.tolist() for b in blocks},
                        "twin_end_stop_hits_before": {b.name: b.end_stop_hits for b in blocks},
                        "lp_predicted_reduction": 1.0 - sol.predicted_peak_share,
                        "lp_predicted_mean_reduction": 1.0 - sol.predicted_mean_share, "lp_solve_s": sol.solve_s,
                        "lp_shape": list(sol.shape)})
        theta = sol.theta
    bar.close()
    return Training(CancellationFilter(theta, zero.pole_hz, zero.sizes, dt), history, opens)


def preview_study(model, disturbances: dict[str, np.ndarray], shaping: CancellationFilter, *, axes: str,
                  previews_s: tuple[float, ...], stroke_share: float = STROKE_SHARE, progress: bool = True,
                  open_peaks: dict | None = None) -> dict:
    """What knowing the disturbance estimate ahead would buy: the LP's optimum (worst reduction over
    ``disturbances``) with the filter family also applied to the estimate ``tau`` ahead, for each ``tau`` of
    ``previews_s`` [s] and for none, linearized around runs of ``shaping``. A linear forecast of the
    estimate from its own past is a causal filter of it -- already in the family -- so what preview adds is
    information the estimate's past does not carry linearly (e.g. where the next rail joint is).
    ``open_peaks`` (name -> open-loop FOUP peaks, e.g. :attr:`Training.open_peaks`) spares those open loops."""
    if any(not (0 < p <= MAX_PREVIEW_S) for p in previews_s):
        raise InputError(f"preview times {previews_s} s must be in (0, {MAX_PREVIEW_S}]")
    act = scene_actuator(model, axes[0])
    response = FeedforwardResponse(model, axes, SHAPED_TUNING.gains(0.0))
    runs = {}  # one run of ``shaping`` per reference serves every preview
    for name, cur in disturbances.items():
        ctl = twin_shaped_dobc(model, axes, shaping, authority=None)  # linearized as train() does
        ctl.record(len(cur))
        open_peak = (open_peaks or {}).get(name)
        open_peak = open_loop_peaks(model, cur, axes) if open_peak is None else open_peak
        runs[name] = (run(model, cur, ctl, axes=axes), ctl, open_peak)
    out = {}
    for tau in progress_bar((0.0, *previews_s), desc="preview LP", enabled=progress):
        blocks = [_linearized(r, ctl, shaping.theta, response, open_peak, name, (tau,) if tau else ())
                  for name, (r, ctl, open_peak) in runs.items()]
        sol = solve(blocks, act["stroke_m"], act["current_limit_a"], stroke_share=stroke_share)
        out[f"{1e3 * tau:g}"] = 1.0 - sol.predicted_peak_share
    return {"lp_worst_reduction_by_preview_ms": out, "stroke_share": stroke_share}
