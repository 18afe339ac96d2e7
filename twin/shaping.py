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

import json
import time
from dataclasses import dataclass, field
from pathlib import Path

import numpy as np
from scipy.optimize import linprog
from scipy.signal import lfilter

from controllers.shaped_dobc import CancellationFilter
from sysid.plant import InputError
from twin.scenes import has_foup

#: LP sample: every 20th 10 kHz sample (2 ms; the FOUP's content is below ~50 Hz)
LP_DECIMATION = 20
#: the filter family the shipped filter was trained with
DEFAULT_POLES_HZ = (8.0,)
DEFAULT_SIZES = (16,)
#: share of the stroke / current limit the LP may plan to use (the stroke protection starts at 0.8 S)
STROKE_SHARE = 0.75
CURRENT_SHARE = 0.9
#: bound on each coefficient (keeps the LP bounded when a basis signal is ~0 on the training data)
THETA_BOUND = 5.0
#: the synthetic references the shipped filter was trained on (judge it on others: 0-99 never were)
SHAPING_SEEDS = tuple(range(100, 107))
#: the shipped filter for ``scene_foup_xy`` (``oht-twin run train_shaped_dobc`` writes a new one)
SHIPPED_FILTER = Path(__file__).resolve().parent / "data" / "shaped_dobc_foup_xy.json"


class FeedforwardResponse:
    """The twin's frictionless linearization with each axis' PD centring closed (one sample late, as the
    loop reads its encoders), from a feed-forward coil current per axis [A] to ``outputs`` (FOUP
    acceleration [m/s^2], stroke [m], coil current [A] per axis), diagonalized: each mode is a first-order
    recursion run by :func:`scipy.signal.lfilter`."""

    def __init__(self, model, axes: str, centring_gains):
        from controllers.dobc import DoublePI, state_space
        from twin.linearize import linearize_frictionless

        lin = linearize_frictionless(model)
        dt = lin.dt
        na = len(axes)
        acts = [lin.actuators.index(f"control_{a}") for a in axes]
        rows_mm = [lin.sensor_rows[f"moving_mass_pos_{a}"].start for a in axes]
        rows_f = [lin.sensor_rows["foup_acc"].start + "xyz".index(a) for a in axes]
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
            raise ValueError(f"the centring loop is unstable on the twin's linearization (|z| = {np.abs(lam).max():.6f})")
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
    from twin.closed_loop import run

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
    from twin.closed_loop import run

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
                 1 - np.abs(r.foup_acc).max(axis=0) / open_peak, r.end_stop_hits)


@dataclass
class Solution:
    theta: np.ndarray
    predicted_peak_share: float  # the LP's t: worst FOUP peak / open-loop peak over the blocks
    solve_s: float
    shape: tuple[int, int]
    predicted_mean_share: float = float("nan")  # mean over the blocks of each one's worst share


def solve(blocks: list[Block], stroke_m: float, current_limit_a: float, *, stroke_share: float = STROKE_SHARE,
          current_share: float = CURRENT_SHARE, theta_bound: float = THETA_BOUND, worst_weight: float = 1.0) -> Solution:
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
    from tqdm import tqdm

    from twin.tuning import SHAPED_TUNING, scene_actuator, twin_shaped_dobc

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
        return twin_shaped_dobc(model, axes, CancellationFilter(theta, zero.pole_hz, zero.sizes, dt), tuning=tuning)

    bar = tqdm(total=len(disturbances) * (iterations + 2), desc="shaping", unit="run", disable=not progress)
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
    from tqdm import tqdm

    from twin.closed_loop import run
    from twin.tuning import SHAPED_TUNING, scene_actuator, twin_shaped_dobc

    if any(not (0 < p <= 0.5) for p in previews_s):
        raise InputError(f"preview times {previews_s} s must be in (0, 0.5]")
    act = scene_actuator(model, axes[0])
    response = FeedforwardResponse(model, axes, SHAPED_TUNING.gains(0.0))
    runs = {}  # one run of ``shaping`` per reference serves every preview
    for name, cur in disturbances.items():
        ctl = twin_shaped_dobc(model, axes, shaping)
        ctl.record(len(cur))
        open_peak = (open_peaks or {}).get(name)
        open_peak = open_loop_peaks(model, cur, axes) if open_peak is None else open_peak
        runs[name] = (run(model, cur, ctl, axes=axes), ctl, open_peak)
    out = {}
    for tau in tqdm((0.0, *previews_s), desc="preview LP", disable=not progress):
        blocks = [_linearized(r, ctl, shaping.theta, response, open_peak, name, (tau,) if tau else ())
                  for name, (r, ctl, open_peak) in runs.items()]
        sol = solve(blocks, act["stroke_m"], act["current_limit_a"], stroke_share=stroke_share)
        out[f"{1e3 * tau:g}"] = 1.0 - sol.predicted_peak_share
    return {"lp_worst_reduction_by_preview_ms": out, "stroke_share": stroke_share}


def write_filter(path: str | Path, shaping: CancellationFilter, meta: dict) -> Path:
    from twin.io import write_atomic

    return write_atomic(Path(path), json.dumps({**meta, "filter": shaping.to_dict()}, indent=1) + "\n")


def read_filter(path: str | Path) -> CancellationFilter:
    """A filter written by :func:`write_filter` (bad file: ``InputError`` naming it)."""
    path = Path(path)
    try:
        return CancellationFilter.from_dict(json.loads(path.read_text())["filter"])
    except FileNotFoundError:
        raise InputError(f"{path}: no such shaping filter file") from None
    except (ValueError, KeyError, TypeError) as e:
        raise InputError(f"{path}: not a shaping filter ({e})") from None


def filter_training(path: str | Path) -> list[str]:
    """The reference names a filter file written by :func:`write_filter` was trained on ([] if it does not
    say); read it with :func:`read_filter` first, which refuses a bad file."""
    training = json.loads(Path(path).read_text()).get("training", [])
    return [str(t) for t in training] if isinstance(training, list) else []


#: what a filter file records of the actuator it was trained for (the values the shaped DOBC reads off the scene)
ACTUATOR_KEYS = ("stroke_m", "current_limit_a", "moving_mass_kg")


def filter_actuator(path: str | Path) -> dict | None:
    """The control VCA a filter file was trained for (:func:`twin.tuning.scene_actuator`'s ``stroke_m``,
    ``current_limit_a``, ``moving_mass_kg``), or None if the file does not say (bad entries: ``InputError``)."""
    act = json.loads(Path(path).read_text()).get("actuator")
    if act is None:
        return None
    try:
        out = {k: float(act[k]) for k in ACTUATOR_KEYS}
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: its actuator entry needs {', '.join(ACTUATOR_KEYS)} as numbers") from None
    if not all(np.isfinite(v) and v > 0 for v in out.values()):
        raise InputError(f"{path}: its actuator entry {out} must be positive")
    return out


#: the goal of issue 5: FOUP peak reduction in both axes on references the controller was not tuned on
GOAL_REDUCTION = 0.6


def judge(model, disturbances: dict[str, np.ndarray], shaping: CancellationFilter, axes: str, *,
          trained_on: list[str] = (), progress: bool = False, open_peaks: dict | None = None) -> dict:
    """Twin DOBC and shaped DOBC on each of ``disturbances`` (the shaped one only on those in ``trained_on``):
    FOUP peak reduction per axis, end-stop hits and stroke peak [m] per reference, and over the references
    not in ``trained_on``: ``worst_untrained`` (the least reduction over axes and references, None if all
    were trained on), ``end_stop_hits_untrained`` and ``summary`` (:func:`summarize`). ``open_peaks`` (name ->
    open-loop FOUP peaks, e.g. :attr:`Training.open_peaks`) spares those open loops."""
    from tqdm import tqdm

    from twin.closed_loop import run
    from twin.tuning import twin_dobc, twin_shaped_dobc

    per = {}
    for name, cur in tqdm(disturbances.items(), desc="judging", unit="reference", disable=not progress):
        open_peak = (open_peaks or {}).get(name)
        open_peak = open_loop_peaks(model, cur, axes) if open_peak is None else open_peak
        entry = {"trained_on": name in trained_on}
        ctls = {"dobc": lambda: twin_dobc(model, axes), "shaped_dobc": lambda: twin_shaped_dobc(model, axes, shaping)}
        for label in (["shaped_dobc"] if entry["trained_on"] else ["dobc", "shaped_dobc"]):
            ctl = ctls[label]()
            r = run(model, cur, ctl, axes=axes)
            entry[label] = {"reduction": dict(zip(axes, (1 - np.abs(r.foup_acc).max(axis=0) / open_peak).tolist())),
                            "end_stop_hits": r.end_stop_hits,
                            "stroke_peak_m": dict(zip(axes, np.abs(r.moving_mass).max(axis=0).tolist()))}
        per[name] = entry
    untrained = [e for e in per.values() if not e["trained_on"]]

    def worst(label):
        return min(min(e[label]["reduction"].values()) for e in untrained) if untrained else None

    return {"references": per, "worst_untrained": {k: worst(k) for k in ("dobc", "shaped_dobc")},
            "end_stop_hits_untrained": {k: sum(e[k]["end_stop_hits"] for e in untrained) for k in ("dobc", "shaped_dobc")},
            "summary": {k: summarize(untrained, k) for k in ("dobc", "shaped_dobc")} if untrained else None}


def summarize(entries: list[dict], label: str, goal: float = GOAL_REDUCTION) -> dict:
    """Over ``entries`` of :func:`judge` (one per reference), controller ``label``: the worst-axis reduction's
    worst / median / mean, each axis' median, how many references reach ``goal`` in every axis, end-stop
    hits (total, and on how many references) and the largest stroke peak [m]."""
    worst_axis = np.array([min(e[label]["reduction"].values()) for e in entries])
    axes = list(entries[0][label]["reduction"])
    hits = [e[label]["end_stop_hits"] for e in entries]
    return {"references": len(entries), "worst": float(worst_axis.min()), "median": float(np.median(worst_axis)),
            "mean": float(worst_axis.mean()),
            "median_by_axis": {a: float(np.median([e[label]["reduction"][a] for e in entries])) for a in axes},
            "goal": goal, "meeting_goal": int(np.sum(worst_axis >= goal)),
            "end_stop_hits": int(sum(hits)), "references_with_hits": int(sum(h > 0 for h in hits)),
            "stroke_peak_m": float(max(max(e[label]["stroke_peak_m"].values()) for e in entries))}


def require_fit(shaping: CancellationFilter, model, axes: str, option: str = "--filter",
                actuator: dict | None = None) -> None:
    """Refuse (``InputError``) a filter made for other axes or another time step than ``model``'s, or trained
    for another ``actuator`` (:func:`filter_actuator`; None: not checked) than the scene's control VCA."""
    from twin.tuning import scene_actuator

    dt = float(model.opt.timestep)
    if shaping.n_axes != len(axes) or abs(shaping.dt_s - dt) > 1e-12:
        raise InputError(f"{option}: a filter for {shaping.n_axes} axes at dt {shaping.dt_s} s, the scene needs "
                         f"{len(axes)} axes ({axes}) at {dt} s")
    if actuator is not None:
        have = scene_actuator(model, axes[0])
        if any(abs(actuator[k] - have[k]) > 1e-9 * have[k] for k in ACTUATOR_KEYS):
            raise InputError(f"{option}: trained for {_actuator_text(actuator)}, the scene's control VCA has "
                             f"{_actuator_text(have)} (give the same --stroke-mm / --force-n / --moving-mass-kg)")


def controller_actuator(args):
    """The checked :class:`twin.optimal_bound.Actuator` of a scenario's ``--force-n`` / ``--stroke-mm`` /
    ``--moving-mass-kg`` (a controller needs some force: ``InputError`` otherwise)."""
    from twin.optimal_bound import actuator_from_args

    act = actuator_from_args(args)
    if act.force_n <= 0:
        raise InputError(f"--force-n {args.force_n!r} must be > 0 for a controller")
    return act


def _actuator_text(a: dict) -> str:
    return f"{a['stroke_m'] * 1e3:g} mm stroke, {a['current_limit_a']:.3g} A, a {a['moving_mass_kg']:g} kg magnet"


def print_judgement(judgement: dict, res: dict) -> None:
    print(f"{'reference':<22}{'':>8}{'DOBC x':>9}{'y':>7}{'hits':>6}{'shaped x':>10}{'y':>7}{'hits':>6}")
    for name, e in judgement["references"].items():
        s = e["shaped_dobc"]
        d = e.get("dobc", {"reduction": {}, "end_stop_hits": "-"})
        print(f"{name[-22:]:<22}{'trained' if e['trained_on'] else 'unseen':>8}"
              f"{100 * d['reduction'].get('x', np.nan):>8.1f}%{100 * d['reduction'].get('y', np.nan):>6.1f}%"
              f"{d['end_stop_hits']:>6}{100 * s['reduction'].get('x', np.nan):>9.1f}%"
              f"{100 * s['reduction'].get('y', np.nan):>6.1f}%{s['end_stop_hits']:>6}")
    last = res["iterations"][-1]
    print(f"LP: worst predicted FOUP reduction over the training references {100 * last['lp_predicted_reduction']:.1f} %")


def judgement_figure(judgement: dict, actuator: dict | None = None):
    """Per untrained reference, FOUP peak reduction of the twin DOBC and the shaped DOBC: worst axis (sorted,
    with the goal) and X against Y; references with end-stop hits circled. ``actuator``
    (:func:`twin.tuning.scene_actuator`) goes into the title."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    entries = [e for e in judgement["references"].values() if not e["trained_on"]]
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.5))
    fig.suptitle(f"{len(entries)} references not trained on"
                 + (f"; control VCA: {_actuator_text(actuator)}" if actuator is not None else ""))
    if not entries:
        ax0.text(0.5, 0.5, "every reference was a training reference", ha="center", transform=ax0.transAxes)
        return fig
    for label, colour in (("dobc", "tab:red"), ("shaped_dobc", "tab:blue")):
        red = np.array([[100 * v for v in e[label]["reduction"].values()] for e in entries])
        hits = np.array([e[label]["end_stop_hits"] > 0 for e in entries])
        order = np.argsort(red.min(axis=1))
        ax0.plot(red.min(axis=1)[order], "o-", color=colour, ms=3, lw=0.8, label=label.replace("_", " "))
        ax0.plot(np.flatnonzero(hits[order]), red.min(axis=1)[order][hits[order]], "ko", mfc="none", ms=8)
        if red.shape[1] == 2:
            ax1.plot(red[:, 0], red[:, 1], "o", color=colour, ms=4, label=label.replace("_", " "))
            ax1.plot(red[hits, 0], red[hits, 1], "ko", mfc="none", ms=9)
    goal = 100 * GOAL_REDUCTION
    ax0.axhline(goal, color="k", ls="--", lw=0.8, label=f"goal {goal:.0f} %")
    ax0.xaxis.set_major_locator(plt.MaxNLocator(integer=True))
    ax0.set_xlabel("reference (sorted per controller)")
    ax0.set_ylabel("FOUP peak reduction, worst axis [%]")
    ax0.legend(fontsize=8, title="o: end-stop hits", title_fontsize=8)
    ax1.axvline(goal, color="k", ls="--", lw=0.8)
    ax1.axhline(goal, color="k", ls="--", lw=0.8)
    ax1.set_xlabel("X reduction [%]")
    ax1.set_ylabel("Y reduction [%]")
    ax1.legend(fontsize=8)
    for g in (ax0, ax1):
        g.grid(True, alpha=0.3)
    fig.tight_layout()
    return fig


def print_summary(judgement: dict) -> None:
    """One line per controller of ``judgement["summary"]``."""
    for label, sm in (judgement.get("summary") or {}).items():
        med = ", ".join(f"{a} {100 * v:.1f}" for a, v in sm["median_by_axis"].items())
        print(f"{label:<12} {sm['references']} unseen references: worst axis worst {100 * sm['worst']:.1f} %, "
              f"median {100 * sm['median']:.1f} %, mean {100 * sm['mean']:.1f} % (median per axis {med}); "
              f"{sm['meeting_goal']} reach {100 * sm['goal']:.0f} % in every axis; end-stop hits "
              f"{sm['end_stop_hits']} on {sm['references_with_hits']} references; stroke peak "
              f"{1e3 * sm['stroke_peak_m']:.2f} mm")


def figure(shaping: CancellationFilter, runs: dict):
    """|W(f)| and its phase per axis, and the judged reference's FOUP acceleration (open loop, DOBC, shaped)."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    f = np.logspace(-1, np.log10(200.0), 400)
    w = shaping.frequency_response(f)
    axes = runs["open_loop"].axes
    fig, grid = plt.subplots(2, 1 + len(axes), figsize=(5 * (1 + len(axes)), 6.5), squeeze=False)
    for i, a in enumerate(axes):
        grid[0, 0].semilogx(f, np.abs(w[i]), label=f"{a}")
        grid[1, 0].semilogx(f, np.degrees(np.angle(w[i])), label=f"{a}")
        for name, style in (("open_loop", "k-"), ("dobc", "r-"), ("shaped_dobc", "b-")):
            r = runs[name]
            grid[0, 1 + i].plot(r.t, r.foup_acc[:, i], style, lw=0.6, label=name.replace("_", " "))
            grid[1, 1 + i].plot(r.t, 1e3 * r.moving_mass[:, i], style, lw=0.6, label=name.replace("_", " "))
        grid[0, 1 + i].set_ylabel(f"a_FOUP,{a} [m/s^2]")
        grid[1, 1 + i].set_ylabel(f"stroke {a} [mm]")
        grid[1, 1 + i].set_xlabel("t [s]")
        grid[0, 1 + i].legend(fontsize=7, loc="upper right")
    grid[0, 0].set_ylabel("|W| (share of the estimate cancelled)")
    grid[1, 0].set_ylabel("phase W [deg]")
    grid[1, 0].set_xlabel("f [Hz]")
    grid[0, 0].legend()
    for g in grid.flat:
        g.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig
