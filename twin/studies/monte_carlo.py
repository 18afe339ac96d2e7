"""Monte Carlo robustness of the twin DOBC over parameter uncertainty and disturbance references.

Each draw scales every non-zero body mass (and its inertia), joint stiffness, joint damping, tendon
stiffness and tendon damping of the scene by its own uniform factor in ``[1 - spread, 1 + spread]``; the
perturbed plant starts from its own rest state (:func:`twin.equilibrium.resettle_home`). The controller is
the twin DOBC designed on the NOMINAL scene (:func:`twin.design.tuning.twin_dobc`), as a real controller would be:
only the plant changes. Open loop and closed loop run on the perturbed plant with the same disturbance
current, and a draw reports the peak reduction of every contract signal (``hand_unit_x|y``,
``foup_acc_x|y``), end-stop hits and saturation.

The disturbance is a coil current into the actuation VCAs (the ILC current of a synthetic reference,
learnt once on the nominal scene by the caller): the same current into a perturbed plant gives another
motion, which is the uncertainty the draw tests (a testbed plays one learnt current whatever its parts
weigh). Draw ``i`` uses disturbance ``seeds[i % len(seeds)]`` (balanced) and its factors come from
``np.random.SeedSequence(seed, spawn_key=(i,))`` -- ``SeedSequence(seed).spawn(n)[i]`` without ``n`` -- so a
draw's numbers never depend on how draws are split into batches or workers.

Runners: :func:`run_batch` runs the draws of a chunk side by side on threads, each draw's runs the compiled
loop of :func:`twin.closed_loop.run` (control law, measurement and MuJoCo's step in compiled code, the GIL
released); :func:`run_sequential` runs each draw through ``twin.closed_loop.run`` one after the other. :func:`run_draws` fans chunks
out to a ``dask.distributed`` client, or runs them in-process. :func:`study` is the whole study: the nominal
plant per disturbance, then the draws, summarized (:func:`summary`).
"""
from __future__ import annotations

import copy
import os
import time
from concurrent.futures import ThreadPoolExecutor
from dataclasses import asdict, dataclass, field
from pathlib import Path
from typing import Callable, NamedTuple

import mujoco
import numpy as np

from sysid.progress import progress_bar
from twin.closed_loop import RUNAWAY_M, run
from twin.design.tuning import GENTLE_TUNING, SHAPED_TUNING, TWIN_TUNING, twin_dobc, twin_gentle_dobc, twin_shaped_dobc
from twin.disturbance import DisturbancePlan, keep_record_check
from twin.equilibrium import resettle_home
from twin.errors import DivergenceError, InputError
from twin.io import partial_on_stop, pyplot, save_figure, write_atomic, write_results
from twin.metrics import change_pct, change_text, peaks, reductions
from twin.scenes import load_model, scene_name

#: the model fields a draw scales, as (group, MjModel array, element kind)
GROUPS = (("body_mass", "body_mass", mujoco.mjtObj.mjOBJ_BODY),
          ("joint_stiffness", "jnt_stiffness", mujoco.mjtObj.mjOBJ_JOINT),
          ("joint_damping", "dof_damping", mujoco.mjtObj.mjOBJ_JOINT),
          ("tendon_stiffness", "tendon_stiffness", mujoco.mjtObj.mjOBJ_TENDON),
          ("tendon_damping", "tendon_damping", mujoco.mjtObj.mjOBJ_TENDON))
#: the contract's peak signals a draw is judged on
SIGNALS = ("hand_unit", "foup_acc")
PERCENTILES = (5, 25, 50, 75, 95)


@dataclass(frozen=True)
class Element:
    """One scaled parameter: ``group`` (see :data:`GROUPS`), element id and name, nominal value (SI)."""

    group: str
    id: int
    name: str
    nominal: float

    @property
    def key(self) -> str:
        return f"{self.group}:{self.name}"


def elements(model: mujoco.MjModel) -> list[Element]:
    """The parameters a draw scales, in model order: every non-zero one of :data:`GROUPS` (a zero stays
    zero: the free joint's stiffness, the stingers' tendons, whose spring is an actuator bias)."""
    out = []
    for group, field_name, obj in GROUPS:
        values = getattr(model, field_name)
        count = {mujoco.mjtObj.mjOBJ_BODY: model.nbody, mujoco.mjtObj.mjOBJ_JOINT: model.njnt,
                 mujoco.mjtObj.mjOBJ_TENDON: model.ntendon}[obj]
        for i in range(count):
            v = float(values[model.jnt_dofadr[i]] if field_name == "dof_damping" else values[i])
            if v != 0.0:
                out.append(Element(group, i, mujoco.mj_id2name(model, obj, i) or f"#{i}", v))
    return out


@dataclass
class Draw:
    """One Monte Carlo draw: its index (negative: the nominal plant), disturbance seed and factors."""

    index: int
    disturbance_seed: int
    factors: np.ndarray  # one per :func:`elements` entry

    @property
    def nominal(self) -> bool:
        return bool(np.all(self.factors == 1.0))


class Choice(NamedTuple):
    """A controller a study can run: its builder ``make(model, axes)``, what it is (for help texts and the
    results) and its tuning (kept with the results)."""

    make: Callable
    what: str
    tuning: object


#: the controllers a study can run, each designed on the nominal scene
CONTROLLERS = {"dobc": Choice(twin_dobc, "twin DOBC (twin.design.tuning.twin_dobc)", TWIN_TUNING),
               "shaped_dobc": Choice(twin_shaped_dobc, "shaped DOBC (twin.design.tuning.twin_shaped_dobc, shipped "
                                     "filter)", SHAPED_TUNING),
               "gentle_dobc": Choice(twin_gentle_dobc, "gentle DOBC (twin.design.tuning.twin_gentle_dobc)",
                                     GENTLE_TUNING)}


def check_options(n_draws: int, spread: float, seeds) -> None:
    """Refuse bad Monte Carlo quantities (``InputError``, one line) before any work."""
    if not (isinstance(n_draws, (int, np.integer)) and n_draws >= 1):
        raise InputError(f"draw count {n_draws!r} must be an integer >= 1")
    if not (np.isfinite(spread) and 0.0 < spread < 1.0):
        raise InputError(f"spread {spread!r} must be in (0, 1) (a factor of 1 +- spread must stay > 0)")
    if len(seeds) < 1:
        raise InputError("a Monte Carlo study needs at least one disturbance seed")


def make_draw(model: mujoco.MjModel, seed: int, index: int, spread: float, seeds) -> Draw:
    """Draw ``index`` of the study of ``seed``: disturbance ``seeds[index % len(seeds)]`` and independent
    uniform factors in ``[1 - spread, 1 + spread)`` from ``SeedSequence(seed, spawn_key=(index,))``."""
    rng = np.random.default_rng(np.random.SeedSequence(seed, spawn_key=(index,)))
    factors = rng.uniform(1.0 - spread, 1.0 + spread, len(elements(model)))
    return Draw(index, int(seeds[index % len(seeds)]), factors)


def make_draws(model: mujoco.MjModel, n_draws: int, seed: int, spread: float, seeds) -> list[Draw]:
    """Draws ``0 .. n_draws - 1`` of the study of ``seed`` (:func:`make_draw`; bad quantities: ``InputError``)."""
    check_options(n_draws, spread, seeds)
    return [make_draw(model, seed, i, spread, seeds) for i in range(n_draws)]


def nominal_draws(model: mujoco.MjModel, seeds) -> list[Draw]:
    """The nominal plant once per disturbance seed (indices -1, -2, ...), for comparison."""
    n = len(elements(model))
    return [Draw(-1 - k, int(s), np.ones(n)) for k, s in enumerate(seeds)]


def perturbed_model(model: mujoco.MjModel, factors: np.ndarray) -> mujoco.MjModel:
    """A copy of ``model`` with each :func:`elements` parameter scaled by its factor, at its own rest.

    A body's inertia scales with its mass (same shape, denser). The ``home`` keyframe becomes the perturbed
    plant's static equilibrium (:func:`twin.equilibrium.resettle_home`: the constants derived from masses
    recomputed, settled with friction off). Factors all 1 return a copy of ``model`` untouched: its ``home``
    is already the settled rest of these parameters.
    """
    els = elements(model)
    factors = np.asarray(factors, dtype=float)
    if factors.shape != (len(els),):
        raise ValueError(f"{factors.shape} factors for {len(els)} parameters")
    m = copy.deepcopy(model)
    if np.all(factors == 1.0):
        return m
    for e, f in zip(els, factors):
        if e.group == "body_mass":
            m.body_mass[e.id] *= f
            m.body_inertia[e.id] *= f
        elif e.group == "joint_stiffness":
            m.jnt_stiffness[e.id] *= f
        elif e.group == "joint_damping":
            adr, n = m.jnt_dofadr[e.id], _dof_count(m, e.id)
            m.dof_damping[adr:adr + n] *= f
        elif e.group == "tendon_stiffness":
            m.tendon_stiffness[e.id] *= f
        else:
            m.tendon_damping[e.id] *= f
    resettle_home(m)
    return m


def _dof_count(model: mujoco.MjModel, j: int) -> int:
    return {int(mujoco.mjtJoint.mjJNT_FREE): 6, int(mujoco.mjtJoint.mjJNT_BALL): 3}.get(int(model.jnt_type[j]), 1)


@dataclass
class Study:
    """What every chunk of draws needs (sent once to each worker): the scene, its disturbances, options.
    ``runner``: ``"batch"`` (:func:`run_batch`) or ``"sequential"`` (:func:`run_sequential`)."""

    scene: str
    axes: str
    disturbances: dict  # seed -> (n, n_axes) current [A]
    quantize: bool = True
    nthread: int = 1
    runner: str = "batch"
    spread: float = 0.2
    controller_name: str = "dobc"  # a key of CONTROLLERS
    _cache: dict = field(default_factory=dict, repr=False, compare=False)

    def nominal_model(self) -> mujoco.MjModel:
        """The scene with bearing friction on (loaded once per process)."""
        if "model" not in self._cache:
            self._cache["model"] = load_model(self.scene, friction=True)
        return self._cache["model"]

    def controller(self):
        """A fresh copy of the controller (:attr:`controller_name`) designed on the nominal scene (designed once
        per process: ~1-3 s)."""
        if "controller" not in self._cache:
            if self.controller_name not in CONTROLLERS:
                raise ValueError(f"Monte Carlo controller {self.controller_name!r} must be "
                                 f"{' or '.join(CONTROLLERS)}")
            make = CONTROLLERS[self.controller_name].make
            self._cache["controller"] = make(self.nominal_model(), self.axes)
        return copy.deepcopy(self._cache["controller"])

    def __getstate__(self):
        state = dict(self.__dict__)
        state["_cache"] = {}
        return state


def _result(draw: Draw, open_peaks: dict | None, closed_peaks: dict | None, hits: int, sat: float,
            diverged: str | None, els: list[Element], clamp_impacts: tuple[int, int] | None = None) -> dict:
    red = None
    if open_peaks is not None and closed_peaks is not None:
        red = reductions(open_peaks, closed_peaks)
    masses = [(e, f) for e, f in zip(els, draw.factors) if e.group == "body_mass"]
    return {"index": draw.index, "disturbance_seed": draw.disturbance_seed,
            "parameters": {"factor_min": float(np.min(draw.factors)), "factor_max": float(np.max(draw.factors)),
                           "total_mass_kg": float(sum(e.nominal * f for e, f in masses))},
            "open_loop": open_peaks, "closed_loop": closed_peaks, "reductions": red,
            "end_stop_hits": int(hits), "saturation_fraction": float(sat), "diverged": diverged,
            # how many times the FOUP reached its clamp's ends, open and closed loop (None: the draw diverged)
            "clamp_impacts": None if clamp_impacts is None else {"open_loop": int(clamp_impacts[0]),
                                                                 "closed_loop": int(clamp_impacts[1])}}


def _draw_runs(study: Study, draw: Draw, runaway_m: float) -> tuple:
    """Open and closed loop of one draw on its perturbed plant (:func:`twin.closed_loop.run`); a divergence
    comes back as its message."""
    model = perturbed_model(study.nominal_model(), draw.factors)
    dist = study.disturbances[draw.disturbance_seed]
    ctl = study.controller()
    try:
        ol = run(model, dist, None, axes=study.axes, quantize=study.quantize, runaway_m=runaway_m)
        cl = run(model, dist, ctl, axes=study.axes, quantize=study.quantize, runaway_m=runaway_m)
    except DivergenceError as exc:
        return None, None, str(exc)
    return ol, cl, None


def run_batch(study: Study, draws: list[Draw], runaway_m: float | None = None) -> list[dict]:
    """The draws of a chunk side by side on ``study.nthread`` threads.

    Each draw's open and closed loop is :func:`twin.closed_loop.run` on the draw's perturbed plant: the
    compiled loop (:func:`twin.kernels.steps`, MuJoCo's ``mj_step`` called from compiled code) runs every
    sample without Python and without the GIL, so the threads step their simulations in parallel, and every
    draw's numbers are those of a single run, bit for bit, whatever the chunk. A run that diverges (non-finite
    or beyond ``runaway_m`` hand unit, a MuJoCo warning) stops; its draw reports where.
    """
    return _rows(study, draws, max(1, min(study.nthread, len(draws))), runaway_m)


def run_sequential(study: Study, draws: list[Draw]) -> list[dict]:
    """Each draw through :func:`twin.closed_loop.run`, open then closed loop, one after the other."""
    return _rows(study, draws, 1)


def _rows(study: Study, draws: list[Draw], threads: int, runaway_m: float | None = None) -> list[dict]:
    runaway_m = RUNAWAY_M if runaway_m is None else runaway_m
    if not draws:
        return []
    els = elements(study.nominal_model())
    study.controller()  # designed once, before the threads copy it
    t0 = time.perf_counter()
    if threads == 1:
        runs = [_draw_runs(study, d, runaway_m) for d in draws]
    else:
        with ThreadPoolExecutor(max_workers=threads) as pool:
            runs = list(pool.map(lambda d: _draw_runs(study, d, runaway_m), draws))
    wall = time.perf_counter() - t0
    out = []
    for d, (ol, cl, why) in zip(draws, runs):
        if why is not None:
            out.append(_result(d, None, None, 0, 0.0, why, els))
        else:
            out.append(_result(d, peaks(ol), peaks(cl), cl.end_stop_hits, cl.saturation_fraction, None, els,
                               (ol.clamp_impacts, cl.clamp_impacts)))
        out[-1]["chunk_wall_s"] = wall
    return out


def run_chunk(study: Study, draws: list[Draw]) -> dict:
    """One chunk of draws by the study's runner, with its wall time and simulated samples (for speed)."""
    t0 = time.perf_counter()
    rows = (run_batch if study.runner == "batch" else run_sequential)(study, draws)
    n = min(len(study.disturbances[d.disturbance_seed]) for d in draws) if draws else 0
    for r in rows:
        r.pop("chunk_wall_s", None)
    return {"rows": rows, "wall_s": time.perf_counter() - t0, "sim_samples": 2 * n * len(draws)}


def chunks(draws: list[Draw], size: int) -> list[list[Draw]]:
    """``draws`` in chunks of ``size`` (>= 1, ``InputError`` otherwise), in order."""
    if size < 1:
        raise InputError(f"batch size {size!r} must be >= 1")
    return [draws[i:i + size] for i in range(0, len(draws), size)]


def run_draws(study: Study, draws: list[Draw], batch_size: int, client=None, progress: bool = True,
              on_chunk=None) -> tuple[list[dict], dict]:
    """Run ``draws`` in chunks of ``batch_size``: on ``client`` (a ``dask.distributed.Client``) or in-process.

    ``on_chunk(rows_so_far)`` is called after every finished chunk (for partial results). Returns the rows
    sorted by draw index, and the speed: wall time [s], simulated samples, draws per minute, us per
    simulated sample (one 10 kHz step of one simulation).
    """
    parts = chunks(draws, batch_size)
    rows: list[dict] = []
    wall_total, samples = 0.0, 0
    t0 = time.perf_counter()
    bar = progress_bar(total=len(draws), desc="monte_carlo", unit="draw", enabled=progress)
    try:
        if client is None:
            results = (run_chunk(study, p) for p in parts)
        else:
            from distributed import as_completed

            shared = client.scatter(study, broadcast=True, hash=False)
            futures = [client.submit(run_chunk, shared, p, pure=False) for p in parts]
            results = (f.result() for f in as_completed(futures))
        for res in results:
            rows.extend(res["rows"])
            wall_total += res["wall_s"]
            samples += res["sim_samples"]
            bar.update(len(res["rows"]))
            if on_chunk is not None:
                on_chunk(sorted(rows, key=lambda r: r["index"]))
    finally:
        bar.close()
    elapsed = time.perf_counter() - t0
    speed = {"elapsed_s": elapsed, "chunk_wall_s_sum": wall_total, "sim_samples": samples,
             "draws_per_min": 60.0 * len(rows) / elapsed if elapsed > 0 else None,
             "us_per_sim_sample": 1e6 * elapsed / samples if samples else None}
    return sorted(rows, key=lambda r: r["index"]), speed


@dataclass
class Result:
    """The draws' rows (sorted by index), the nominal plant's (in the order of the disturbance seeds), the
    speed of the draws (:func:`run_draws`), the figure's title and ``results.json``'s content."""

    rows: list[dict]
    nominal: list[dict]
    speed: dict
    runner: str
    title: str
    results: dict


def study(model: mujoco.MjModel, plans: dict[int, DisturbancePlan], out: Path, *, scene: str, n_draws: int,
          spread: float = 0.2, seed: int = 0, batch_size: int = 16, runner: str = "batch", threads: int | None = None,
          controller: str = "dobc", client=None, cluster_label: str | None = None, progress: bool = True) -> Result:
    """The nominal plant once per disturbance, then ``n_draws`` perturbed plants, summarized (:func:`summary`).

    Parameters
    ----------
    model : mujoco.MjModel
        The nominal scene ``scene`` (its parameters are the ones a draw scales).
    plans : dict
        Disturbance seed (a label for a CSV) -> planned disturbance, learnt here by ILC where needed; draw
        ``i`` plays seed ``i % len(plans)`` of them (in order).
    spread : float
        Factors uniform in ``[1 - spread, 1 + spread)``, ``0 < spread < 1``.
    seed : int
        Seed of the parameter draws.
    batch_size : int
        Draws per chunk (stepped together by the ``"batch"`` runner; ``"sequential"``: one run at a time).
    threads : int, optional
        Threads of each batch (default: every core in-process, 1 on a dask client).
    controller : str
        A key of :data:`CONTROLLERS`.
    client : dask.distributed.Client, optional
        Where the chunks run (:func:`connect`; None: in-process); ``cluster_label`` says what it is.
    out : Path
        Where the synthetic references (``reference_acc_seed<S>.csv``) and, if the study is stopped, partial
        results go.
    """
    seeds = list(plans)
    check_options(n_draws, spread, seeds)
    chunks([], batch_size)
    if runner not in ("batch", "sequential"):
        raise InputError(f"Monte Carlo runner {runner!r} must be batch or sequential")
    if threads is not None and threads < 1:
        raise InputError(f"thread count {threads} must be >= 1")
    if controller not in CONTROLLERS:
        raise InputError(f"Monte Carlo controller {controller!r} must be {' or '.join(CONTROLLERS)}")
    with partial_on_stop(out / "results.json", "learning the disturbances"):
        dists = {s: p.realize() for s, p in plans.items()}
    for s, d in dists.items():
        if d.reference_text is not None:
            write_atomic(out / f"reference_acc_seed{s}.csv", d.reference_text)
    warning = keep_record_check(next(iter(dists.values())), out)  # a user's record is one for every seed
    if warning is not None:
        print(warning)
    axes = next(iter(dists.values())).axes
    threads = threads or ((os.cpu_count() or 1) if client is None else 1)
    setup = Study(str(scene), axes, {s: d.current_a for s, d in dists.items()}, runner=runner, nthread=threads,
                  spread=spread, controller_name=controller)
    els = elements(model)
    draws = make_draws(model, n_draws, seed, spread, seeds)
    by_index = {d.index: d for d in draws + nominal_draws(model, seeds)}
    info = {"scene": scene_name(scene), "axes": axes, "draws": n_draws, "spread": spread,
            "seed": seed, "disturbance_seeds": seeds,
            "disturbances": {str(s): d.source for s, d in dists.items()},
            "disturbance_note": "each disturbance current is learnt once by ILC on the nominal scene and "
                                "replayed on every perturbed plant of its seed",
            "controller": CONTROLLERS[controller].what + " designed on the nominal scene",
            "tuning": asdict(CONTROLLERS[controller].tuning),
            "runner": runner, "batch_size": batch_size,
            "threads_per_batch": threads,
            "cluster": cluster_label,
            "parameters": [{"key": e.key, "nominal": e.nominal} for e in els]}
    nominal: list[dict] = []
    rows: list[dict] = []

    def report(partial: bool, speed=None) -> dict:
        summ = summary(rows, nominal, els, by_index)
        return {**info, "metrics": nominal_metrics(nominal), "summary": summ, "nominal_runs": nominal,
                "per_draw": rows, "speed": speed, "partial": partial}

    with partial_on_stop(out / "results.json", "monte carlo", lambda: report(True)):
        done, _ = run_draws(setup, nominal_draws(model, seeds), batch_size, client, progress=False)
        nominal[:] = sorted(done, key=lambda r: -r["index"])  # in the order of the seeds
        _, speed = run_draws(setup, draws, batch_size, client, progress=progress,
                             on_chunk=lambda r: rows.__setitem__(slice(None), r))
    title = f"{info['scene']}: {n_draws} draws, +-{100 * spread:g} %"
    return Result(rows, nominal, speed, runner, title, report(False, speed))


def score(row: dict) -> float:
    """A draw's worst reduction over the contract signals; -inf if it diverged."""
    return -np.inf if row["reductions"] is None else float(min(row["reductions"].values()))


def summary(rows: list[dict], nominal: list[dict], els: list[Element], draws: dict[int, Draw]) -> dict:
    """Distribution of reductions per signal (percentiles over draws that did not diverge), the worst
    draw with its full parameters, per-signal worst draws, end-stop and divergence counts, the draws whose FOUP
    reaches its clamp's ends open and closed loop, and the nominal plant's reductions per disturbance seed."""
    ok = [r for r in rows if r["reductions"] is not None]
    sigs = list(ok[0]["reductions"]) if ok else []
    dist = {}
    for s in sigs:
        v = np.array([r["reductions"][s] for r in ok])
        worst = ok[int(np.argmin(v))]
        dist[s] = {"mean": float(v.mean()), "min": float(v.min()), "max": float(v.max()),
                   **{f"p{p}": float(np.percentile(v, p)) for p in PERCENTILES},
                   "worst_draw": worst["index"]}
    out = {"n_draws": len(rows), "n_diverged": len(rows) - len(ok),
           "n_with_end_stop_hits": sum(1 for r in rows if r["end_stop_hits"] > 0),
           "n_on_clamp_ends": {k: sum(1 for r in rows if (r.get("clamp_impacts") or {}).get(k, 0) > 0)
                               for k in ("open_loop", "closed_loop")},
           "reductions": dist, "nominal_reductions": {str(r["disturbance_seed"]): r["reductions"] for r in nominal}}
    if rows:
        w = min(rows, key=score)
        d = draws[w["index"]]
        out["worst"] = {**w, "score": None if w["reductions"] is None else score(w),
                        "factors": {e.key: float(f) for e, f in zip(els, d.factors)}}
    return out


def nominal_metrics(nominal: list[dict]) -> dict:
    """The contract's ``metrics.<signal>`` (open/closed peaks, reduction) of the nominal plant on the first
    disturbance seed, with its end-stop hits and saturation."""
    if not nominal or nominal[0]["reductions"] is None:
        return {}
    r = nominal[0]
    out = {s: {"open_loop_peak": r["open_loop"][s], "closed_loop_peak": r["closed_loop"][s], "reduction": v}
           for s, v in r["reductions"].items()}
    return {**out, "end_stop_hits": r["end_stop_hits"], "saturation_fraction": r["saturation_fraction"],
            "disturbance_seed": r["disturbance_seed"]}


class SchedulerUnreachable(InputError):
    """A dask scheduler that did not answer (``address``; ``reason``: one line)."""

    def __init__(self, address: str, reason: str):
        super().__init__(f"dask scheduler {address!r}: cannot reach it ({reason})")
        self.address, self.reason = address, reason


def require_cluster():
    """``distributed``'s ``Client`` and ``LocalCluster``, or ``InputError`` (one line) when the optional
    ``cluster`` extra is not installed."""
    try:
        from distributed import Client, LocalCluster
    except ImportError:
        raise InputError("a dask cluster needs dask and distributed: pip install -e \".[cluster]\" "
                         "(without --scheduler / --workers the draws run in-process)") from None
    return Client, LocalCluster


def connect(scheduler: str | None = None, workers: int | None = None, processes: bool = True,
            timeout_s: float = 10.0):
    """A ``dask.distributed`` client: on ``scheduler`` (an address), on a LocalCluster of ``workers`` (bound
    to 127.0.0.1, one thread each, no dashboard), or ``(None, None)`` for in-process. An unreachable
    scheduler (:class:`SchedulerUnreachable`) or a bad worker count raises ``InputError`` (one line) before
    any work."""
    if scheduler is None and workers is None:
        return None, None
    if scheduler is not None and workers is not None:
        raise InputError("a dask client is on a scheduler or on a LocalCluster of workers, not both")
    Client, LocalCluster = require_cluster()
    if workers is not None:
        if not (isinstance(workers, (int, np.integer)) and workers >= 1):
            raise InputError(f"worker count {workers!r} must be an integer >= 1")
        where = {"host": "127.0.0.1"} if processes else {}  # threads talk over inproc://, no socket
        cluster = LocalCluster(n_workers=int(workers), threads_per_worker=1, processes=processes,
                               dashboard_address=None, silence_logs=40, **where)
        return Client(cluster), cluster
    try:
        return Client(scheduler, timeout=f"{timeout_s}s"), None
    except (OSError, TimeoutError, ValueError, TypeError) as exc:
        raise SchedulerUnreachable(scheduler, " ".join(str(exc).split())[:160]) from None


def disconnect(client, cluster) -> None:
    """Close what :func:`connect` opened (None: nothing)."""
    if client is not None:
        client.close()
    if cluster is not None:
        cluster.close()


def save(s: Result, out: Path) -> None:
    """``monte_carlo.png`` and ``results.json`` into ``out``."""
    save_figure(histogram_figure(s.rows, s.nominal, s.title), out / "monte_carlo.png")
    write_results(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """The distribution table (:func:`print_table`)."""
    print_table(s.results["summary"])


def speed_text(s: Result) -> str:
    """How fast the draws ran: draws per minute and us per simulated sample, with the runner."""
    return (f"{s.speed['draws_per_min']:.1f} draws/min, {s.speed['us_per_sim_sample']:.2f} us per simulated sample "
            f"({s.runner})")


def print_table(summ: dict) -> None:
    """The distribution as a table of peak changes vs open loop: nominal (mean over seeds), percentiles, worst.

    A change's percentile p is the reduction's percentile 100 - p with the sign turned, so the columns run
    from the best draws (p5, most negative) to the worst.
    """
    seeds = len(summ["nominal_reductions"])
    print(f"{'signal':<13} {'nominal':>8} {'p5':>8} {'median':>8} {'p75':>8} {'p95':>8} {'worst':>8}"
          "  (peak change vs open loop, negative: smaller"
          + (f"; nominal: the mean of the {seeds} disturbance seeds' nominal runs, each in results.json)" if seeds > 1
             else ")"))
    for s, d in summ["reductions"].items():
        nom = [v[s] for v in summ["nominal_reductions"].values() if v is not None]
        nm = change_text(np.mean(nom), 1) if nom else "-"
        print(f"{s:<13} {nm:>8} " + " ".join(f"{change_text(d[k], 1):>8}"
                                            for k in ("p95", "p50", "p25", "p5", "min")))
    w = summ.get("worst")
    if w is not None:
        what = w["diverged"] or f"worst peak change {change_text(w['score'], 1)}"
        print(f"worst draw {w['index']} (disturbance seed {w['disturbance_seed']}): {what}, end-stop hits "
              f"{w['end_stop_hits']}; {summ['n_with_end_stop_hits']} of {summ['n_draws']} draws hit an end stop, "
              f"{summ['n_diverged']} diverged")
    clamp = summ.get("n_on_clamp_ends", {})
    if clamp.get("open_loop") or clamp.get("closed_loop"):
        print(f"the FOUP reaches its clamp's ends in {clamp['open_loop']} of {summ['n_draws']} draws open loop, "
              f"{clamp['closed_loop']} with the controller")


def histogram_figure(rows: list[dict], nominal: list[dict], title: str):
    """Histogram of each signal's peak change vs open loop [%] over the draws, stacked by disturbance seed; the
    nominal plant per seed (dashed) and the worst draw of each signal (red) marked."""
    plt = pyplot()
    ok = [r for r in rows if r["reductions"] is not None]
    sigs = list(ok[0]["reductions"]) if ok else []
    seeds = sorted({r["disturbance_seed"] for r in ok})
    fig, axs = plt.subplots(1, max(1, len(sigs)), figsize=(3.4 * max(1, len(sigs)), 3.2), squeeze=False)
    for ax, s in zip(axs[0], sigs):
        v = change_pct([r["reductions"][s] for r in ok])
        per_seed = [change_pct([r["reductions"][s] for r in ok if r["disturbance_seed"] == sd]) for sd in seeds]
        ax.hist(per_seed, bins=np.linspace(v.min(), v.max(), max(5, min(30, len(v) // 3)) + 1), stacked=True,
                label=[f"seed {sd}" for sd in seeds], alpha=0.85)
        for r in nominal:
            if r["reductions"] is not None:
                ax.axvline(change_pct(r["reductions"][s]), color="k", ls="--", lw=0.8)
        ax.axvline(v.max(), color="tab:red", lw=1.2)  # the worst draw: the largest change
        ax.set_xlabel(f"{s} peak change [%]\n(negative: smaller)")
        ax.grid(True, alpha=0.3)
    axs[0][0].set_ylabel("draws")
    axs[0][0].legend(fontsize=7, title="disturbance", title_fontsize=7)
    fig.suptitle(title + " (dashed: nominal plant per seed; red: worst draw of the signal)", fontsize=9)
    fig.tight_layout()
    return fig
