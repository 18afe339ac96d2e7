"""Shaped-DOBC filter files: the cancellation filter, the references it was trained on and its actuator.

A file is JSON: ``filter`` (:meth:`controllers.shaped_dobc.CancellationFilter.to_dict`), and what the
training recorded beside it: ``training`` (reference names), ``actuator`` (the control VCA it was trained
for, :data:`twin.actuator.ACTUATOR_KEYS`), ``scene``, ``stroke_share``. The filter shipped for
``scene_foup_xy`` is :data:`SHIPPED_FILTER` (``oht-twin run train_shaped_dobc`` writes new ones).
"""
from __future__ import annotations

import json
from pathlib import Path

import numpy as np

from controllers.shaped_dobc import CancellationFilter
from twin.actuator import ACTUATOR_KEYS, describe, scene_actuator
from twin.errors import InputError
from twin.io import write_atomic

#: the shipped filter for ``scene_foup_xy``
SHIPPED_FILTER = Path(__file__).resolve().parent.parent / "data" / "shaped_dobc_foup_xy.json"


def write_filter(path: str | Path, shaping: CancellationFilter, meta: dict) -> Path:
    """Write ``shaping`` with ``meta`` (training, actuator, ...) atomically to ``path``."""
    return write_atomic(Path(path), json.dumps({**meta, "filter": shaping.to_dict()}, indent=1) + "\n")


def _entries(path: str | Path) -> dict:
    path = Path(path)
    try:
        entries = json.loads(path.read_text())
    except FileNotFoundError:
        raise InputError(f"{path}: no such shaping filter file") from None
    except ValueError as e:
        raise InputError(f"{path}: not a shaping filter ({e})") from None
    if not isinstance(entries, dict):
        raise InputError(f"{path}: not a shaping filter (not a JSON object)")
    return entries


def read_filter(path: str | Path) -> CancellationFilter:
    """A filter written by :func:`write_filter` (bad file: ``InputError`` naming it)."""
    entries = _entries(path)
    try:
        return CancellationFilter.from_dict(entries["filter"])
    except (ValueError, KeyError, TypeError) as e:
        raise InputError(f"{path}: not a shaping filter ({e})") from None


def filter_training(path: str | Path) -> list[str]:
    """The reference names a filter file was trained on ([] if it does not say)."""
    training = _entries(path).get("training", [])
    return [str(t) for t in training] if isinstance(training, list) else []


def filter_actuator(path: str | Path) -> dict | None:
    """The control VCA a filter file was trained for (:func:`twin.actuator.scene_actuator`'s ``stroke_m``,
    ``current_limit_a``, ``moving_mass_kg``), or None if the file does not say (bad entries: ``InputError``)."""
    act = _entries(path).get("actuator")
    if act is None:
        return None
    try:
        out = {k: float(act[k]) for k in ACTUATOR_KEYS}
    except (KeyError, TypeError, ValueError):
        raise InputError(f"{path}: its actuator entry needs {', '.join(ACTUATOR_KEYS)} as numbers") from None
    if not all(np.isfinite(v) and v > 0 for v in out.values()):
        raise InputError(f"{path}: its actuator entry {out} must be positive")
    return out


def require_fit(shaping: CancellationFilter, model, axes: str, source: str = "filter",
                actuator: dict | None = None, hint: str = "run it on the actuator it was trained for") -> None:
    """Refuse (``InputError``, the message starting with ``source``) a filter made for other axes or another
    time step than ``model``'s, or trained for another ``actuator`` (:func:`filter_actuator`; None: not
    checked) than the scene's control VCA; ``hint`` says what to do then."""
    dt = float(model.opt.timestep)
    if shaping.n_axes != len(axes) or abs(shaping.dt_s - dt) > 1e-12:
        raise InputError(f"{source}: a filter for {shaping.n_axes} axes at dt {shaping.dt_s} s, the scene needs "
                         f"{len(axes)} axes ({axes}) at {dt} s")
    if actuator is not None:
        have = scene_actuator(model, axes[0])
        if any(abs(actuator[k] - have[k]) > 1e-9 * have[k] for k in ACTUATOR_KEYS):
            raise InputError(f"{source}: trained for {describe(actuator)}, the scene's control VCA has "
                             f"{describe(have)} ({hint})")
