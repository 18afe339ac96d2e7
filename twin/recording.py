"""Rerun recordings of twin runs: time series of every run overlaid, a 3D view, one blueprint.

Entity tree (SI units, one child per run so open and closed loop overlay in the same plot):

    hand_unit/{x,y}/<run>                    hand-unit displacement [um]
    foup/acc/{x,y}/<run>                     FOUP acceleration [m/s^2]
    control_vca/{x,y}/stroke/<run>           moving-mass stroke [mm], with stroke/limit_{lo,hi} (+-11.2 mm)
    control_vca/{x,y}/current/<run>          control coil current [A]
    disturbance/{x,y}/<run>                  actuation coil current [A]
    world/...                                bodies and cables of the main run, downsampled
    cases/<case>/hand_unit/{x,y}/<run>, ...  more runs, by case (``cases``), each case in its own tab

The displacements are logged in um and mm, the units the plots are read in (values like 3e-4 m read badly off
an axis). One legend, on the first plot, names the runs for all of them (the colours are the same throughout);
a thesis recipe's run (``*_thesis``) is drawn thin and translucent, so that the scenario's own controller shows
through where the recipe chatters at its limit.

Bulk data goes through ``rr.send_columns``; static metadata (names, colours, geometry) is logged once.
The file is written by a recording stream of its own (no viewer, no display needed).

By default each time series is decimated for display by min/max: per bucket of samples (2 ms at 10 kHz) the
smallest and the largest sample are kept at their own times, so every peak and every end-stop approach stays
in the plot, at a tenth of the size (measured: 2.9 MB against 26.7 MB for three two-axis runs of 4 s of noise).
``full_rate=True`` keeps every sample.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np
import rerun as rr
import rerun.blueprint as rrb

from controllers.constants import CONTROL_STROKE_M
from twin.actuator import scene_actuator
from twin.closed_loop import Run

TIMELINE = "time"
_COLORS = [(120, 120, 120), (220, 60, 40), (40, 120, 220), (40, 170, 90), (200, 150, 30)]


#: points per second per series the display decimation keeps (two per bucket) [1/s]
DISPLAY_POINTS_PER_S = 1000.0


def minmax_decimate(t: np.ndarray, x: np.ndarray, bucket: int) -> tuple[np.ndarray, np.ndarray]:
    """``(t, x)`` reduced to the smallest and the largest sample of each run of ``bucket`` samples, each at its
    own time and in time order (a shorter last bucket included): the envelope a plot of every sample shows, the
    global extremes among them. ``bucket`` <= 2 returns the series as it is."""
    t, x = np.asarray(t, dtype=float), np.asarray(x, dtype=float)
    if bucket <= 2 or len(x) <= 2:
        return t, x
    n_full = len(x) // bucket
    idx = np.arange(n_full * bucket).reshape(n_full, bucket)
    rows = x[:n_full * bucket].reshape(n_full, bucket)
    pair = np.sort(np.stack([idx[np.arange(n_full), rows.argmin(axis=1)],
                             idx[np.arange(n_full), rows.argmax(axis=1)]], axis=1), axis=1).ravel()
    if len(x) > n_full * bucket:
        rest = np.arange(n_full * bucket, len(x))
        pair = np.concatenate([pair, np.sort([rest[x[rest].argmin()], rest[x[rest].argmax()]])])
    keep = np.unique(pair)
    return t[keep], x[keep]


def _series(rec, path: str, t: np.ndarray, values: np.ndarray, bucket: int = 1) -> None:
    t, values = minmax_decimate(t, values, bucket)
    rr.send_columns(path, indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                    columns=rr.Scalars.columns(scalars=values), recording=rec)


def _plots(axes: str, has_foup: bool, prefix: str = "") -> list:
    """One time-series view per signal and axis, under ``prefix`` (a case's subtree, or the main runs'); the first
    holds the legend of them all."""
    views = [(f"hand_unit/{a}", f"hand unit {a} [um]") for a in axes]
    if has_foup:
        views += [(f"foup/acc/{a}", f"FOUP acc {a} [m/s^2]") for a in axes]
    views += [(f"control_vca/{a}/stroke", f"stroke {a} [mm] (black: end stops)") for a in axes]
    views += [(f"control_vca/{a}/current", f"control current {a} [A]") for a in axes]
    views += [(f"disturbance/{a}", f"disturbance current {a} [A]") for a in axes]
    return [rrb.TimeSeriesView(origin=f"{prefix}/{origin}", name=name,
                               plot_legend=rrb.PlotLegend(corner=rrb.Corner2D.RightTop, visible=k == 0))
            for k, (origin, name) in enumerate(views)]


def blueprint(axes: str, has_foup: bool, with_3d: bool, cases=()) -> rrb.Blueprint:
    """The main runs' views (beside the 3D view ``with_3d``) and, with ``cases``, one more tab per case."""
    grid = rrb.Grid(*_plots(axes, has_foup))
    main = rrb.Horizontal(rrb.Spatial3DView(origin="/world", name="twin"), grid, column_shares=[2, 3]) \
        if with_3d else grid
    if cases:
        main = rrb.Tabs(rrb.Vertical(main, name="runs"),
                        *(rrb.Grid(*_plots(axes, has_foup, f"/cases/{c}"), name=c) for c in cases))
    return rrb.Blueprint(main, collapse_panels=True)


def _geometry(rec, model: mujoco.MjModel) -> list[int]:
    """Boxes for every body's geoms in the body frame (static); returns the bodies drawn."""
    bodies = []
    for b in range(1, model.nbody):
        geoms = [g for g in range(model.ngeom) if model.geom_bodyid[g] == b]
        if not geoms:
            continue
        half, centers, colors = [], [], []
        for g in geoms:
            size = model.geom_size[g]
            kind = model.geom_type[g]
            if kind == mujoco.mjtGeom.mjGEOM_BOX:
                h = size
            elif kind in (mujoco.mjtGeom.mjGEOM_CYLINDER, mujoco.mjtGeom.mjGEOM_CAPSULE):
                h = np.array([size[0], size[0], size[1] + (size[0] if kind == mujoco.mjtGeom.mjGEOM_CAPSULE else 0)])
            else:
                h = np.full(3, size[0])
            half.append(h)
            centers.append(model.geom_pos[g])
            colors.append((np.clip(model.geom_rgba[g][:3], 0, 1) * 255).astype(np.uint8))
        name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
        rr.log(f"world/{name}", rr.Boxes3D(half_sizes=half, centers=centers, colors=colors), static=True, recording=rec)
        bodies.append(b)
    return bodies


def _runs(rec, prefix: str, runs: dict[str, Run], axes: str, has_foup: bool, bucket: int, stroke_m: float) -> None:
    """``runs``' time series under ``prefix``, and the end stops at +-``stroke_m`` [m] beside the strokes."""
    first = next(iter(runs.values()))
    for c, (name, r) in enumerate(runs.items()):
        recipe = name.endswith("_thesis")  # thin and translucent: the scenario's own runs show through it
        color, width = (*_COLORS[c % len(_COLORS)], 90 if recipe else 255), 0.8 if recipe else 1.5
        for i, a in enumerate(axes):
            signals = {f"{prefix}hand_unit/{a}/{name}": 1e6 * r.hand_unit[:, i],
                       f"{prefix}control_vca/{a}/stroke/{name}": 1e3 * r.moving_mass[:, i],
                       f"{prefix}control_vca/{a}/current/{name}": r.control_current[:, i],
                       f"{prefix}disturbance/{a}/{name}": r.disturbance_current[:, i]}
            if has_foup:
                signals[f"{prefix}foup/acc/{a}/{name}"] = r.foup_acc[:, i]
            for entity, values in signals.items():
                # zoomed out, the viewer aggregates points per pixel: min/max keeps every peak on screen (its
                # default averages them, and a 30 s run then showed a third of its largest current)
                rr.log(entity, rr.SeriesLines(colors=[color], names=[name], widths=[width],
                                              aggregation_policy="minmax"), static=True, recording=rec)
                _series(rec, entity, r.t, values, bucket)
    for a in axes:
        for label, v in (("limit_hi", 1e3 * stroke_m), ("limit_lo", -1e3 * stroke_m)):
            entity = f"{prefix}control_vca/{a}/stroke/{label}"
            rr.log(entity, rr.SeriesLines(colors=[(0, 0, 0)], names=["end stop"], widths=[1.0]), static=True,
                   recording=rec)
            _series(rec, entity, np.array([first.t[0], first.t[-1]]), np.array([v, v]))


def write_recording(path: str | Path, runs: dict[str, Run], *, title: str, model: mujoco.MjModel | None = None,
                    poses: dict | None = None, recording_id: str | None = None, full_rate: bool = False,
                    cases: dict[str, dict[str, Run]] | None = None) -> Path:
    """Write ``runs`` (name -> :class:`twin.closed_loop.Run`) to ``path`` (.rrd).

    ``poses`` (from :func:`twin.closed_loop.run` with ``pose_every``) and ``model`` add the 3D view of the
    run they belong to. ``cases`` (case -> runs) go under ``cases/<case>/``, one tab each. The time series are
    min/max-decimated to :data:`DISPLAY_POINTS_PER_S` unless ``full_rate``. Written to a temporary name, then
    renamed (atomic).
    """
    path = Path(path)
    tmp = path.with_name(f".{path.name}.tmp")
    first = next(iter(runs.values()))
    axes = first.axes
    has_foup = first.foup_acc is not None
    rec = rr.RecordingStream("oht_twin", recording_id=recording_id or title)
    rec.save(str(tmp), default_blueprint=blueprint(axes, has_foup, poses is not None and model is not None,
                                                   tuple(cases or ())))
    rr.log("description", rr.TextDocument(title), static=True, recording=rec)
    dt = float(first.t[1] - first.t[0]) if len(first.t) > 1 else 1.0
    bucket = 1 if full_rate else max(1, int(round(2.0 / (DISPLAY_POINTS_PER_S * dt))))
    stroke = scene_actuator(model, axes[0])["stroke_m"] if model is not None else CONTROL_STROKE_M
    for prefix, group in (("", runs), *((f"cases/{c}/", g) for c, g in (cases or {}).items())):
        _runs(rec, prefix, group, axes, has_foup, bucket, stroke)
    if poses is not None and model is not None:
        bodies = _geometry(rec, model)
        t = poses["t"]
        for b in bodies:
            name = mujoco.mj_id2name(model, mujoco.mjtObj.mjOBJ_BODY, b)
            quat = poses["xquat"][:, b][:, [1, 2, 3, 0]]  # MuJoCo w,x,y,z -> rerun x,y,z,w
            rr.send_columns(f"world/{name}", indexes=[rr.TimeColumn(TIMELINE, duration=t)],
                            columns=rr.Transform3D.columns(translation=poses["xpos"][:, b], quaternion=quat),
                            recording=rec)
        for k, tk in enumerate(t):
            rec.set_time(TIMELINE, duration=float(tk))
            rr.log("world/tendons", rr.LineStrips3D(poses["tendons"][k], radii=0.003, colors=[(30, 30, 30)]),
                   recording=rec)
    rec.flush()
    rec.disconnect()
    tmp.replace(path)
    return path
