"""The disturbance every chapter-4 scenario plays: a coil-current profile for the actuation VCAs.

A user's current CSV is played as is; an acceleration reference (a user's CSV, or the seeded synthetic
OHT reference) is turned into the current that reproduces it by ILC (:mod:`twin.learn_disturbance`, read
back from :mod:`twin.disturbance_cache` when this scene and reference were learnt before). A request is
checked first (:func:`plan_disturbance`, before any work) and realized after (:meth:`DisturbancePlan.realize`).
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

import numpy as np

from sysid.csvio import read_current_csv, reference_csv_text, resample
from sysid.reference import DEFAULT_KIND, oht_reference
from twin import learn_disturbance
from twin.clamp_stroke import open_loop_clamp
from twin.disturbance_cache import learnt_current
from twin.errors import InputError
from twin.io import write_atomic, write_results
from twin.scenes import disturbance_range_a, driven_axes, load_model

#: the shortest disturbance a scenario plays [s]: a thousand samples at the scenes' 1e-4 s step, one period at 10 Hz
MIN_PLAYED_S = 0.1


@dataclass
class Disturbance:
    t: np.ndarray  # [s] on the scene's step
    current_a: np.ndarray  # (n, n_axes)
    axes: str
    source: str
    reference_text: str | None = None  # the synthetic reference, for the scenario to keep with its results
    #: a user's record: how well the learnt current reproduces it open loop (:func:`record_check`), else None
    replay: dict | None = None
    #: where the reference (a record or the synthetic one) starts on ``t`` [s]: the learnt current's lead-in
    #: before it; 0 for a played current
    record_start_s: float = 0.0


@dataclass
class DisturbancePlan:
    """A checked disturbance request; :meth:`realize` does the work (the ILC, if one is needed)."""

    scene: object
    axes: str
    dt: float
    duration_s: float | None
    source: str
    played: Disturbance | None = None  # a current CSV: ready as is
    ilc_setup: object = None
    reference_text: str | None = None

    def realize(self, progress: bool = False) -> Disturbance:
        """The disturbance: the played CSV, or the ILC's current (read back from
        :mod:`twin.disturbance_cache` when this scene and reference were learnt before)."""
        dist = self.played
        if dist is None:
            learnt, run = learnt_current(self.ilc_setup, progress=progress)
            # the project's own references are checked by its tests; a user's record is checked every time (by
            # the ILC's own replay when it was learnt now)
            check = (record_check(self.ilc_setup, learnt, None if run is None else run["metrics"])
                     if self.reference_text is None else None)
            dist = Disturbance(self.ilc_setup.t, _idle_beyond(learnt, self.axes), self.axes, self.source,
                               self.reference_text, check, self.ilc_setup.lead_s)
        if self.duration_s is not None:
            n = int(round(self.duration_s / self.dt))
            # what was played, said where the source is (results.json's "disturbance", the console)
            cut = (f" (its first {n * self.dt:.3g} s of {len(dist.t) * self.dt:.3g} s: --duration)" if n < len(dist.t)
                   else "")
            dist = Disturbance(dist.t[:n], dist.current_a[:n], dist.axes, dist.source + cut, dist.reference_text,
                               dist.replay, dist.record_start_s)
        return dist


def record_check(setup, current_a: np.ndarray, metrics: dict | None = None) -> dict:
    """What ``oht-twin ilc`` reports of a learnt current, for a current read from the cache as well: its open-loop
    replay on the scene against the reference (:func:`twin.learn_disturbance.replay`; ``metrics``: that replay's
    metrics, when the ILC has just run it), the replay targets, the share of samples at the current limit, the
    record's conditioning and the hand-unit displacement it asks for."""
    if metrics is None:
        metrics = learn_disturbance.replay(setup.model, setup.reference, current_a, setup.axes,
                                           setup.record)["metrics"]
    return {"method": setup.method, "open_loop_replay": metrics,
            "replay_targets": learn_disturbance.replay_targets(metrics),
            "saturation_fraction": learn_disturbance.saturation_fraction(setup.model, current_a, setup.axes),
            "conditioning": setup.conditioning, "record_displacement_peak_m": setup.record_displacement_peak_m,
            "record_displacement_band_shares": setup.record_displacement_band_shares, "kept_drift": setup.kept_drift}


def plan_disturbance(scene, *, current_csv: str | Path | None = None, reference_csv: str | Path | None = None,
                     seed: int = 0, duration_s: float | None = None, kind: str = DEFAULT_KIND,
                     conditioning: dict | None = None, model_update: bool = False) -> DisturbancePlan:
    """Check a disturbance request before any work (bad input raises ``InputError``).

    Parameters
    ----------
    current_csv, reference_csv : path, optional
        At most one: a current profile to play, or an acceleration reference to learn it from by ILC.
        Neither: the seeded synthetic OHT reference.
    seed : int
        Seed of the synthetic reference.
    kind : str
        Kind of the synthetic reference (:data:`sysid.reference.KINDS`).
    duration_s : float, optional
        Length the scenario needs [s]; a profile shorter than that is refused.
    conditioning : dict, optional
        How a user's record is conditioned before the ILC: any of ``condition`` (bool), ``highpass_hz``,
        ``taper_s`` (:func:`twin.learn_disturbance.prepare_ilc`'s defaults otherwise); only with ``reference_csv``.
    model_update : bool
        The ILC learns on the twin's measured response after its third iteration
        (:func:`twin.learn_disturbance.prepare_ilc`); not for a played current.
    """
    if current_csv is not None and reference_csv is not None:
        raise InputError("a disturbance is a current profile or an acceleration reference, not both")
    if model_update and current_csv is not None:
        raise InputError("a played --current is not learnt: the ILC's model update does not apply")
    conditioning = dict(conditioning or {})
    if conditioning and reference_csv is None:
        raise InputError("conditioning options apply to an acceleration record (--reference-acc) only")
    unknown = set(conditioning) - {"condition", "highpass_hz", "taper_s"}
    if unknown:
        raise ValueError(f"unknown conditioning options {sorted(unknown)}")
    if duration_s is not None and not (np.isfinite(duration_s) and duration_s >= MIN_PLAYED_S):
        raise InputError(f"disturbance duration {duration_s} s must be >= {MIN_PLAYED_S:g} s")
    model = load_model(scene)
    axes = driven_axes(model)
    dt = float(model.opt.timestep)
    if current_csv is not None:
        t, cur, cur_axes = read_current_csv(current_csv)
        _check_axes(current_csv, cur_axes, axes, "current_x_A")
        _check_current_limits(current_csv, model, cur, cur_axes)
        grid, cur = resample(t, cur, dt)
        source = str(current_csv) + _idle_note(cur_axes, axes)
        plan = DisturbancePlan(scene, axes, dt, duration_s, source,
                               played=Disturbance(grid, _idle_beyond(cur, axes), axes, source))
        length = grid[-1] + dt
        if duration_s is not None and not np.any(cur[:int(round(duration_s / dt))]):
            raise InputError(f"{current_csv}: carries no current in its first {duration_s:g} s (--duration): the runs "
                             f"would play rest alone")
    else:
        text = None
        with tempfile.TemporaryDirectory() as tmp:
            if reference_csv is None:
                t, acc = oht_reference(seed, kind=kind, axes=axes)
                text = reference_csv_text(t, acc)
                reference_csv = write_atomic(Path(tmp) / "reference_acc.csv", text)
                source = (f"ILC of the synthetic OHT reference, seed {seed}" if kind == DEFAULT_KIND else
                          f"ILC of the synthetic OHT reference of kind {kind}, seed {seed}")
            # learnt with the bearing friction on, as every scenario plays it, so that the open loop reproduces
            # the reference; the synthetic reference is conditioned by construction, a user's record here
            setup = learn_disturbance.prepare_ilc(scene, reference_csv, model_update=model_update,
                                                  **({"condition": False} if text is not None else conditioning))
            _check_axes(reference_csv, setup.axes, axes)
            if text is None:
                source = f"ILC of {reference_csv}" + _idle_note(setup.axes, axes)
            if model_update:
                source += " (learnt with the model update)"
        plan = DisturbancePlan(scene, axes, dt, duration_s, source, ilc_setup=setup, reference_text=text)
        length = setup.t[-1] + dt
        if duration_s is not None and duration_s <= setup.lead_s:
            what = "the reference" if text is not None else "the record"
            raise InputError(f"--duration {duration_s:g} s ends before {what} begins: within the learnt current's "
                             f"{setup.lead_s:g} s lead-in")
    if duration_s is not None and length < duration_s - 1e-9:
        raise InputError(f"{plan.source}: lasts {length:g} s, the scenario needs {duration_s:g} s")
    return plan


def _check_axes(path, given: str, driven: str, first_column: str = "acc_x_mps2") -> None:
    """A profile may leave the scene's later axes out (an X-only record on a two-axis scene), not carry more
    (``first_column``: the X column's name, for the remedy)."""
    if not driven.startswith(given):
        remedy = (f": give it the X column alone (time_s,{first_column}), or use a two-axis scene (foup_xy)"
                  if given.startswith(driven) else "")
        raise InputError(f"{path}: has columns for axes {given!r}, the scene drives {driven!r}{remedy}")


#: a played current may pass its coil's limit by this share: a learnt current written at the limit to 9 digits
CURRENT_LIMIT_TOL = 1e-6


def _check_current_limits(path, model, current_a: np.ndarray, axes: str) -> None:
    """A played current must lie within its actuation VCA's range: MuJoCo would clip it, and the run would play
    another disturbance than the file's (:class:`InputError` naming the column, its peak and the limit)."""
    for c, (a, (lo, hi)) in enumerate(zip(axes, disturbance_range_a(model, axes))):
        col = current_a[:, c]
        k = int(np.argmax(np.maximum(col - hi, lo - col)))
        if col[k] > hi + CURRENT_LIMIT_TOL * abs(hi) or col[k] < lo - CURRENT_LIMIT_TOL * abs(lo):
            # far past the coil, yet within it read as mA: a logger's unit
            in_ma = abs(col[k]) >= 5.0 * max(-lo, hi) and lo <= col.min() / 1000.0 and col.max() / 1000.0 <= hi
            unit = "; in mA? divide it by 1000" if in_ma else ""
            raise InputError(f"{path}: current_{a}_A reaches {col[k]:.4g} A, beyond the {a.upper()} actuation VCA's "
                             f"{lo:g} to {hi:g} A (its coil cannot carry it; played, it would be clipped){unit}")


def _idle_note(given: str, driven: str) -> str:
    idle = driven[len(given):]
    return "" if not idle else f" ({given.upper()} only; the {'/'.join(idle.upper())} actuation VCA idle)"


def _idle_beyond(current_a: np.ndarray, driven: str) -> np.ndarray:
    """``current_a`` with a zero column for each driven axis it leaves out: that actuation VCA carries no current."""
    cur = np.asarray(current_a, dtype=float)
    missing = len(driven) - cur.shape[1]
    return cur if missing == 0 else np.hstack([cur, np.zeros((len(cur), missing))])


def record_report(dist: Disturbance) -> dict | None:
    """A user's record's check as kept beside the results: its source, the replay check (``dist.replay``) and its
    warning lines (:func:`twin.learn_disturbance.replay_warnings`); None for any other disturbance."""
    if dist.replay is None:
        return None
    return {"source": dist.source, **dist.replay, "warnings": learn_disturbance.replay_warnings(dist.replay)}


def keep_record_check(dist: Disturbance, out: Path) -> str | None:
    """For a user's record (``dist.replay`` set): write the check to ``out / "disturbance.json"`` and return the
    warning lines: the twin does not reproduce the record, the record drives the FOUP onto its clamp ends (None
    if neither, or for any other disturbance)."""
    report = record_report(dist)
    if report is None:
        return None
    write_results(out / "disturbance.json", report)
    return "\n".join(report["warnings"]) or None


def keep_clamp_check(model, dist: Disturbance, out: Path) -> str | None:
    """For a disturbance that is not a user's record (the synthetic reference, a played current) on a scene with
    clamp ends: write its open-loop clamp travel (:func:`twin.clamp_stroke.open_loop_clamp`) to ``out / "disturbance.json"`` and
    return the warning line when it reaches the ends, whose FOUP peaks are then impacts (None if it does not,
    for a user's record, whose check :func:`keep_record_check` keeps, or without clamp ends)."""
    if dist.replay is not None:
        return None
    clamp = open_loop_clamp(model, dist.current_a, dist.axes)
    if not clamp:
        return None
    warning = learn_disturbance.clamp_warning(clamp, "the disturbance")
    write_results(out / "disturbance.json", {"source": dist.source, "open_loop_clamp": clamp,
                                             "warnings": [] if warning is None else [warning]})
    return warning
