"""The physical limit: the lowest FOUP acceleration peak any controller of a given actuator could reach.

A controller knows the disturbance only as it happens; the bound knows all of it in advance (non-causal),
so no controller can beat it. For one axis and one disturbance it is the linear program

    minimize    t
    subject to  |a_FOUP[k]| <= t,  |stroke[k]| <= margin x stroke,  |i[k]| <= F / gear   (every k)
                a_FOUP = a_open + G_a i,  stroke = s_open + G_s i

with ``a_open``, ``s_open`` the twin's own open-loop response to the disturbance (MuJoCo, friction on)
and ``G`` the control VCA's current -> FOUP acceleration / stroke path from the twin's linearization
(``mjd_transitionFD``). Superposing the linear control path on the twin's open loop makes the bound exact
where it must be -- with no force allowed it equals the open-loop peak -- and leaves one approximation,
the linear control path (checked by replaying the optimal current on the twin, :func:`replay`).

``G`` is put in modal form (real 1x1 / 2x2 blocks) at the LP's step, keeping the modes below ``f_max_hz``
that the control current can excite and the FOUP acceleration or stroke can see, with the static
contribution of the others kept in the feedthrough. The states are LP variables tied by the sparse
dynamics (four non-zeros per row), solved by HiGHS (``scipy.optimize.linprog``). The current is held
over each LP step (zero-order hold), so a 10 kHz controller could do a little better than the bound on
a coarse LP grid; the FOUP peak is counted on the LP grid only, which can only lower the bound.
"""
from __future__ import annotations

import time
from dataclasses import asdict, dataclass
from pathlib import Path

import mujoco
import numpy as np
import scipy.sparse as sp
from scipy.optimize import linprog

from controllers.constants import OBSERVER_Q_FOUP_RAD_S
from sysid.progress import progress_bar
from twin import names, scenes
from twin.actuator import THESIS_ACTUATOR, Actuator, with_actuator
from twin.closed_loop import Run, run
from twin.design.tuning import thesis_dobc, twin_dobc, twin_pid
from twin.disturbance import Disturbance
from twin.errors import InputError
from twin.io import finish_time_grid, pyplot, run_each, save_figure, write_results
from twin.linearize import linearize_frictionless, modal_form
from twin.metrics import change_text, peaks, reduction, results

#: default LP step [s]: 200 Hz, 4 samples per period of the highest structural mode the FOUP sees (~48 Hz)
BOUND_DT_S = 0.005


@dataclass
class ModalPath:
    """Control current [A] -> FOUP acceleration [m/s^2] and stroke [m] of one axis, discrete, modal.

    ``x[k+1] = A x[k] + b i[k]``, ``a[k] = c_acc x[k] + d_acc i[k]``, ``s[k] = c_stroke x[k] + d_stroke
    i[k]``, ``A`` block diagonal (real modes and 2x2 blocks of complex pairs), step ``dt_s``.
    """

    A: sp.csr_matrix
    b: np.ndarray
    c_acc: np.ndarray
    d_acc: float
    c_stroke: np.ndarray
    d_stroke: float
    dt_s: float
    modes_hz: np.ndarray  # natural frequency of each kept mode
    dropped_hz: np.ndarray
    gear_n_per_a: float

    @property
    def n_states(self) -> int:
        return len(self.b)

    def response(self, current_a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """FOUP acceleration and stroke [m/s^2, m] for a current held over each step, from rest."""
        u = np.asarray(current_a, dtype=float)
        x = np.zeros(self.n_states)
        acc, stroke = np.zeros(len(u)), np.zeros(len(u))
        for k, uk in enumerate(u):
            acc[k] = self.c_acc @ x + self.d_acc * uk
            stroke[k] = self.c_stroke @ x + self.d_stroke * uk
            x = self.A @ x + self.b * uk
        return acc, stroke


def control_path(model: mujoco.MjModel, axis: str, dt_s: float = BOUND_DT_S, *, f_max_hz: float | None = None,
                 rel_tol: float = 1e-6) -> ModalPath:
    """The linearized control path of ``axis`` at the LP step ``dt_s`` (a multiple of the scene's step).

    Parameters
    ----------
    model : mujoco.MjModel
        The scene (its frictionless linearization at ``home`` is taken).
    f_max_hz : float, optional
        Modes above this [Hz] are dropped, their static gain kept (default: 0.4 / dt_s, below Nyquist).
    rel_tol : float
        Modes whose peak contribution to both outputs is below this share of the largest are dropped.
    """
    step = check_step(model, dt_s)
    f_max_hz = 0.4 / dt_s if f_max_hz is None else float(f_max_hz)
    lin = linearize_frictionless(model)
    A, b, c, d = lin.siso(names.control(axis), names.FOUP_ACC, names.component(axis))
    _, _, cs, ds = lin.siso(names.control(axis), names.moving_mass_pos(axis))
    mf = modal_form(A, b, np.vstack([c, cs]), np.vstack([d, ds]), lin.dt, step=step, f_max_hz=f_max_hz,
                    rel_tol=rel_tol)
    # scale each mode so its input gain is 1 (the LP's states then sit near the current's size)
    sizes = [len(blk) for blk in mf.blocks]
    starts = np.cumsum([0] + sizes[:-1])
    scale = np.repeat([max(np.abs(mf.B[k:k + n, 0]).max(), 1e-300) for k, n in zip(starts, sizes)], sizes)
    gear = float(model.actuator_gear[model.actuator(names.control(axis)).id, 0])
    return ModalPath(sp.block_diag(mf.blocks, format="csr"), mf.B[:, 0] / scale, mf.C[0] * scale,
                     float(mf.D[0, 0]), mf.C[1] * scale, float(mf.D[1, 0]), float(dt_s), mf.modes_hz,
                     mf.dropped_hz, gear)


@dataclass
class Bound:
    """The optimum of one axis: ``peak_mps2``, and the least-stroke current within the slack of it (its
    FOUP acceleration and stroke on the LP grid)."""

    peak_mps2: float
    open_loop_peak_mps2: float
    current_a: np.ndarray
    acc_mps2: np.ndarray
    stroke_m: np.ndarray
    dt_s: float
    solve_s: float
    n_variables: int

    def summary(self) -> dict:
        return {"peak": self.peak_mps2, "open_loop_peak": self.open_loop_peak_mps2,
                "current_peak_a": float(np.max(np.abs(self.current_a))),
                "plan_acc_peak": float(np.max(np.abs(self.acc_mps2))),
                "plan_stroke_peak_m": float(np.max(np.abs(self.stroke_m))), "lp_dt_s": self.dt_s,
                "lp_solve_s": self.solve_s, "lp_variables": self.n_variables}


def solve(path: ModalPath, acc_open: np.ndarray, stroke_open: np.ndarray, actuator: Actuator, *,
          slack: float = 0.05, n_peak: int | None = None) -> Bound:
    """The LP of the module docstring on ``path``'s grid; ``acc_open``, ``stroke_open`` sampled on it.

    ``n_peak``: the FOUP peak counts over the first ``n_peak`` samples only (the record); the stroke
    limit holds over all of them (a quiet tail after the record, so that the plan must also leave the
    magnet able to stop, as a real run would have to).

    The peak-optimal current is not unique (any plan under the peak will do), and the first optimum found
    rides the force and stroke limits. A second LP picks, among the plans within ``slack`` of the optimal
    peak, the one with the smallest stroke: the plan to replay, and the stroke the bound really needs.
    """
    a0 = np.asarray(acc_open, dtype=float)
    s0 = np.asarray(stroke_open, dtype=float)
    n, m = len(a0), path.n_states
    n_peak = n if n_peak is None else int(n_peak)
    if len(s0) != n or not 2 <= n_peak <= n:
        raise InputError(f"open-loop acceleration ({n}) and stroke ({len(s0)}) need the same length >= 2")
    s_max = actuator.stroke_margin * actuator.stroke_m
    if np.max(np.abs(s0)) > s_max:
        raise InputError(f"the open-loop stroke {np.max(np.abs(s0)) * 1e3:.2f} mm already exceeds the "
                         f"{s_max * 1e3:.2f} mm the bound may use")
    i_max = actuator.force_n / path.gear_n_per_a
    # variables [i_0..i_{n-1}, x_1..x_n (m each), t, s]; x_0 = 0; t bounds |acc|, s bounds |stroke|
    nx = n * m
    shift = sp.eye(n, k=-1, format="csr")
    dyn = sp.hstack([-sp.kron(sp.eye(n), sp.csr_matrix(path.b[:, None])),
                     sp.eye(nx) - sp.kron(shift, path.A), sp.csr_matrix((nx, 2))], format="csr")
    acc = sp.hstack([path.d_acc * sp.eye(n), sp.kron(shift, sp.csr_matrix(path.c_acc[None, :]))]).tocsr()[:n_peak]
    stroke = sp.hstack([path.d_stroke * sp.eye(n), sp.kron(shift, sp.csr_matrix(path.c_stroke[None, :]))])
    ones, zeros = sp.csr_matrix(np.ones((n, 1))), sp.csr_matrix((n, 1))
    a_ub = sp.vstack([sp.hstack([acc, -ones[:n_peak], zeros[:n_peak]]), sp.hstack([-acc, -ones[:n_peak], zeros[:n_peak]]),
                      sp.hstack([stroke, zeros, -ones]), sp.hstack([-stroke, zeros, -ones])], format="csr")
    b_ub = np.concatenate([-a0[:n_peak], a0[:n_peak], -s0, s0])
    lower = np.concatenate([np.full(n, -i_max), np.full(nx, -np.inf), [0.0, 0.0]])
    upper = np.concatenate([np.full(n, i_max), np.full(nx, np.inf), [np.inf, s_max]])
    t0 = time.perf_counter()
    x = None
    for stage in ("peak", "stroke"):
        cost = np.zeros(n + nx + 2)
        cost[-2 if stage == "peak" else -1] = 1.0
        res = linprog(cost, A_ub=a_ub, b_ub=b_ub, A_eq=dyn, b_eq=np.zeros(nx),
                      bounds=np.column_stack([lower, upper]), method="highs-ipm")
        if res.status != 0:
            raise RuntimeError(f"optimal-bound LP ({stage} stage) did not solve: {res.message}")
        if stage == "peak":
            peak = float(res.x[-2])
            upper[-2] = (1.0 + slack) * peak + 1e-9
        x = res.x
    solve_s = time.perf_counter() - t0
    current = x[:n]
    da, ds = path.response(current)
    return Bound(peak, float(np.max(np.abs(a0[:n_peak]))), current[:n_peak], (a0 + da)[:n_peak], (s0 + ds)[:n_peak],
                 path.dt_s, solve_s, len(cost))


def check_step(model: mujoco.MjModel, dt_s: float) -> int:
    """The LP step ``dt_s`` [s] in scene steps; not a positive multiple of the scene's step raises
    ``InputError``."""
    h = float(model.opt.timestep)
    ratio = dt_s / h
    if not (np.isfinite(dt_s) and dt_s > 0) or abs(ratio - round(ratio)) > 1e-6 or round(ratio) < 1:
        raise InputError(f"bound step {dt_s!r} s must be a positive multiple of the scene's {h:g} s step")
    return int(round(ratio))


def lp_grid_rows(n: int, step: int) -> np.ndarray:
    """The twin's log rows on the LP's grid: sample k of the grid is the state after k x ``step`` twin steps,
    the log's row k x step - 1 (of ``n`` rows)."""
    return np.arange(step - 1, n, step)


def axis_bound(model: mujoco.MjModel, open_run, axis: str, actuator: Actuator = THESIS_ACTUATOR,
               dt_s: float = BOUND_DT_S, n_record: int | None = None) -> tuple[Bound, ModalPath]:
    """The bound of one axis for the disturbance of ``open_run`` (a :class:`twin.closed_loop.Run` of the
    open loop on ``model`` with ``actuator``, see :func:`twin.actuator.with_actuator`); the peak counts over its first
    ``n_record`` samples (default all; the rest is the quiet tail of :func:`solve`)."""
    step = check_step(model, dt_s)
    i = open_run.axes.index(axis)
    path = control_path(model, axis, dt_s)
    rows = lp_grid_rows(len(open_run.t), step)
    acc0 = np.concatenate([[0.0], open_run.foup_acc[rows, i]])[:len(rows)]
    s0 = np.concatenate([[0.0], open_run.moving_mass[rows, i]])[:len(rows)]
    # the record ends with the state after its last step, LP sample n_record / step
    n_peak = None if n_record is None else min(len(rows), n_record // step + 1)
    return solve(path, acc0, s0, actuator, n_peak=n_peak), path


class _Playback:
    """A 'controller' that plays a fixed current (held over each LP step): the bound's current on the twin."""

    def __init__(self, current_a: np.ndarray, step: int):
        self.current = np.repeat(np.asarray(current_a, dtype=float), step, axis=0)
        self.limit = np.inf

    def reset(self, batch: int = 1) -> None:
        self.k = 0

    def step(self, x_hu, x_mm) -> np.ndarray:
        out = self.current[min(self.k, len(self.current) - 1)][None, :]
        self.k += 1
        return out


def replay(model: mujoco.MjModel, disturbance_a: np.ndarray, bounds: dict[str, Bound], axes: str):
    """Play the bounds' currents on the twin with the disturbance: how the linear plan fares on the
    nonlinear twin (friction, cable geometry). Returns the :class:`twin.closed_loop.Run`."""
    step = check_step(model, next(iter(bounds.values())).dt_s)
    n = len(disturbance_a)
    cur = np.zeros(((n + step - 1) // step, len(axes)))
    for j, a in enumerate(axes):
        if a in bounds:
            c = bounds[a].current_a[:len(cur)]
            cur[:len(c), j] = c
    return run(model, disturbance_a, _Playback(cur, step), axes=axes, compiled=False)


def bound_section(model: mujoco.MjModel, disturbance_a: np.ndarray, axes: str, runs: dict,
                  actuator: Actuator = THESIS_ACTUATOR, dt_s: float = BOUND_DT_S, *, tail_s: float = 0.5,
                  do_replay: bool = True, progress: bool = True) -> tuple[dict, dict]:
    """``results.json["bound"]``: per ``foup_acc_<axis>`` the bound and every run's peak against it.

    The open loop is run again with ``tail_s`` of quiet after the record (the plan must leave the magnet
    able to stop). For each of ``runs``, on the LP's own grid (the samples the bound's peak is over:
    :func:`lp_grid_rows`): ``peak_lp_grid``, ``peak_over_bound`` (>= 1 unless the linear model errs) and
    ``share_of_possible_reduction`` = (open - run) / (open - bound), the part of the reduction the actuator
    allows that the run achieved; ``peak`` is the run's 10 kHz peak over the record, ``open_loop_peak`` the
    open loop's, ``open_loop_peak_lp_grid`` its peak on the grid. ``do_replay``: also play the plan on the twin
    (:func:`replay`).

    Returns
    -------
    section : dict
    plans : dict
        Axis -> :class:`Bound` (the plans, for figures).
    """
    n = len(disturbance_a)
    padded = np.vstack([disturbance_a, np.zeros((int(round(tail_s / model.opt.timestep)), len(axes)))])
    open_run = run(model, padded, None, axes=axes)
    open_peaks = np.max(np.abs(open_run.foup_acc[:n]), axis=0)
    bounds, out = {}, {}
    grid = lp_grid_rows(n, check_step(model, dt_s))  # the samples each bound's peak is over
    for j, a in enumerate(progress_bar(axes, desc="optimal-bound LP per axis", enabled=progress)):
        b, path = axis_bound(model, open_run, a, actuator, dt_s, n_record=n)
        bounds[a] = b
        entry = {**b.summary(), "modes_hz": np.round(path.modes_hz, 2).tolist(),
                 "dropped_modes_hz": path.dropped_hz.tolist(), "tail_s": tail_s, "controllers": {}}
        entry["open_loop_peak_lp_grid"] = open_grid = entry["open_loop_peak"]
        entry["open_loop_peak"] = float(open_peaks[j])
        for name, r in runs.items():
            p_grid = float(np.max(np.abs(r.foup_acc[grid, j])))
            entry["controllers"][name] = {"peak": peaks(r)[f"foup_acc_{a}"], "peak_lp_grid": p_grid,
                                          "peak_over_bound": p_grid / b.peak_mps2,
                                          "share_of_possible_reduction": (open_grid - p_grid) / (open_grid - b.peak_mps2)}
        out[f"foup_acc_{a}"] = entry
    if do_replay:
        rep = replay(model, padded, bounds, axes)
        for j, a in enumerate(axes):
            out[f"foup_acc_{a}"]["replayed_on_twin_peak"] = float(np.max(np.abs(rep.foup_acc[:n, j])))
            out[f"foup_acc_{a}"]["replayed_end_stop_hits"] = rep.end_stop_hits
    out["actuator"] = {**asdict(actuator), "momentum_ns": actuator.momentum_ns()}
    return out, bounds


def require_foup(model: mujoco.MjModel, scene) -> None:
    """Refuse (``InputError``) a scene without a FOUP: the bound is on the FOUP's acceleration."""
    scenes.require_foup(model, scene, "the bound is on the FOUP's acceleration")


@dataclass
class Result:
    """The runs (``open_loop``, ``pid``, ``dobc``, ``dobc_thesis``), the bound's plans per axis and
    ``results.json``'s content (its ``bound`` the section of :func:`bound_section`)."""

    runs: dict[str, Run]
    plans: dict[str, Bound]
    results: dict

    @property
    def bound(self) -> dict:
        return self.results["bound"]


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, scene: str, actuator: Actuator = THESIS_ACTUATOR,
          dt_s: float = BOUND_DT_S, progress: bool = True) -> Result:
    """The bound of ``actuator`` for ``dist`` against the twin's controllers on that actuator.

    Parameters
    ----------
    model : mujoco.MjModel
        The scene with friction on (must have a FOUP); its control VCAs are resized to ``actuator``
        (:func:`twin.actuator.with_actuator`).
    dist : twin.disturbance.Disturbance
    out : Path
        Partial results go to ``out / "results.json"`` if a run is stopped.
    scene : str
        The scene as the user named it (recorded in the results).
    actuator : twin.actuator.Actuator
    dt_s : float
        The LP step [s], a multiple of the scene's step.
    progress : bool
        A bar over the LP's axes.
    """
    require_foup(model, scene)
    check_step(model, dt_s)
    model = with_actuator(model, actuator)
    info = {"scene": scene, "disturbance": dist.source}
    cur, axes = dist.current_a, dist.axes
    runs = run_each({
        "open_loop": lambda: run(model, cur, None, axes=axes),
        "pid": lambda: run(model, cur, twin_pid(model, axes), axes=axes),
        "dobc": lambda: run(model, cur, twin_dobc(model, axes), axes=axes),
        "dobc_thesis": lambda: run(model, cur, thesis_dobc(model, axes, OBSERVER_Q_FOUP_RAD_S, "zoh"), axes=axes)},
        out, info)
    bound, plans = bound_section(model, cur, axes, runs, actuator, dt_s, progress=progress)
    return Result(runs, plans, results(runs, "dobc", extra={**info, "bound": bound}))


def save(result: Result, out: Path) -> None:
    """``optimal_bound.png`` and ``results.json`` into ``out``."""
    res = result.results
    save_figure(figure(result.runs, result.plans, title=f"optimal_bound on {res['scene']}: {res['disturbance']}"),
                out / "optimal_bound.png")
    write_results(out / "results.json", result.results)


def print_summary(result: Result) -> None:
    """:func:`print_bound` of the result's bound section."""
    print_bound(result.bound)


def print_bound(section: dict) -> None:
    """One line per axis: open loop, bound and each controller's 10 kHz peak with its change vs open loop
    (negative: smaller); its ratio to the bound and the share of the possible reduction it achieved, both on the
    bound's grid."""
    for sig, e in section.items():
        if not sig.startswith("foup_acc"):
            continue
        op = e["open_loop_peak"]
        ctl = ", ".join(f"{k} {v['peak']:.3f} ({change_text(reduction(op, v['peak']))}, {v['peak_over_bound']:.0f}x "
                        f"the bound on its grid, {100 * v['share_of_possible_reduction']:.0f} % of the possible "
                        "reduction)"
                        for k, v in e["controllers"].items() if k != "open_loop")
        rep = f"; plan replayed on the twin {e['replayed_on_twin_peak']:.3f}" if "replayed_on_twin_peak" in e else ""
        print(f"{sig}: open loop {op:.3f} m/s^2, bound {e['peak']:.3g} m/s^2 "
              f"({change_text(reduction(op, e['peak']))}, stroke "
              f"{e['plan_stroke_peak_m'] * 1e3:.1f} mm, current {e['current_peak_a']:.2f} A{rep}); {ctl}")


def figure(runs: dict, plans: dict, title: str | None = None):
    """FOUP acceleration per axis: open loop, the main controller, the bound's plan; and its stroke; under
    ``title`` (the scene and its disturbance)."""
    plt = pyplot()
    axes = list(plans)
    fig, grid = plt.subplots(len(axes), 2, figsize=(11, 3.0 * len(axes)), squeeze=False)
    if title is not None:
        fig.suptitle(title, fontsize=10)
    for i, a in enumerate(axes):
        b = plans[a]
        tb = np.arange(len(b.acc_mps2)) * b.dt_s
        for name, style in (("open_loop", "k-"), ("dobc", "r-")):
            if name in runs:
                r = runs[name]
                grid[i, 0].plot(r.t, r.foup_acc[:, i], style, lw=0.7, label=name.replace("_", " "))
                grid[i, 1].plot(r.t, r.moving_mass[:, i] * 1e3, style, lw=0.7, label=name.replace("_", " "))
        grid[i, 0].plot(tb, b.acc_mps2, "b-", lw=0.9, label=f"bound's plan (peak {b.peak_mps2:.3g} m/s^2)")
        grid[i, 1].plot(tb, b.stroke_m * 1e3, "b-", lw=0.9, label="bound's plan")
        grid[i, 0].set_ylabel(f"a_FOUP,{a} [m/s^2]")
        grid[i, 1].set_ylabel(f"stroke {a} [mm]")
    return finish_time_grid(fig, grid)
