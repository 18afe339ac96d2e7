"""The controllers a study judges: the shipped ones chosen, designed once on the scene, and a user's own, each
checked before any work (built, stepped once from rest); a fresh copy per run."""
from __future__ import annotations

import copy

import mujoco
import numpy as np

from twin.closed_loop import check_output
from twin.design.tuning import SHIPPED
from twin.errors import InputError
from twin.scenes import has_foup, load_model, scene_name

#: the shipped controller that is tied to one scene: its filter was trained on foup_xy
SCENE_OF = {"shaped_dobc": "foup_xy"}
#: the shipped controller that needs a FOUP: the LQG's design model carries the FOUP's accelerometer
NEEDS_FOUP = {"lqg"}


class Controllers:
    """Each shipped controller chosen (``chosen``: names of :data:`twin.design.tuning.SHIPPED`), designed once on
    the scene, and any of the user's own (``own``: name -> builder ``(model, axes) -> controller`` with
    ``reset(batch)`` and ``step(x_hu, x_mm) -> current``, as :func:`twin.closed_loop.run` drives it), each
    checked before any work; a fresh copy per run."""

    def __init__(self, model: mujoco.MjModel, axes: str, chosen, own: dict | None = None):
        unknown = [c for c in chosen if c not in SHIPPED]
        if unknown:
            raise InputError(f"controller {unknown[0]!r} must be one of {', '.join(SHIPPED)}")
        self._made = {name: SHIPPED[name](model, axes) for name in chosen}
        for name, make in (own or {}).items():
            if name in self._made or name in SHIPPED:
                raise InputError(f"a controller of your own named {name!r} would hide the shipped one: rename it")
            try:
                ctl = make(model, axes)
            except Exception as exc:  # the user's code: one line, before any work
                raise InputError(f"controller {name!r}: make(model, axes) failed: {type(exc).__name__}: "
                                 f"{exc}") from None
            missing = [m for m in ("reset", "step") if not callable(getattr(ctl, m, None))]
            if missing:
                raise InputError(f"controller {name!r} ({type(ctl).__name__}) has no {' or '.join(missing)}(): it "
                                 f"needs reset(batch) and step(x_hu, x_mm) -> current (twin.closed_loop.run)")
            _trial_step(name, ctl, len(axes))
            self._made[name] = ctl
        self.own = set(own or {})

    def names(self) -> list[str]:
        return list(self._made)

    def fresh(self, name: str):
        return copy.deepcopy(self._made[name])


def _trial_step(name: str, ctl, n_axes: int) -> None:
    """One step of a copy of the user's controller from rest, so that a wrong output is refused before any work."""
    trial = copy.deepcopy(ctl)
    rest = np.zeros((1, n_axes))
    # a controller that reads the accelerometer is stepped with it, as twin.closed_loop.run steps it
    readings = (rest, rest.copy(), rest.copy()) if getattr(ctl, "reads_acceleration", False) else (rest, rest.copy())
    try:
        trial.reset(1)
        out = trial.step(*readings)
    except Exception as exc:  # the user's code: one line
        raise InputError(f"controller {name!r}: a first step from rest failed: {type(exc).__name__}: {exc}") from None
    try:
        check_output(out, n_axes)
    except InputError as exc:
        raise InputError(f"controller {name!r}: {exc}") from None
    if not np.all(np.isfinite(out)):
        raise InputError(f"controller {name!r}: a first step from rest returned a non-finite current "
                         f"{np.asarray(out, dtype=float).tolist()} A")


def choose(text: str | None, scene, own_files=()) -> list[str]:
    """The shipped controllers ``--controllers`` asks for on ``scene``: ``text`` comma-separated names (None:
    every shipped one that fits the scene, :data:`SCENE_OF` and :data:`NEEDS_FOUP`). Refused (``InputError``): an
    unknown name, none at all without a controller file of one's own, or one asked for on a scene it was not made
    for."""
    foup = has_foup(load_model(scene))

    def fits(c: str) -> bool:
        return SCENE_OF.get(c, scene_name(scene)) == scene_name(scene) and (foup or c not in NEEDS_FOUP)

    if text is None:
        return [c for c in SHIPPED if fits(c)]
    chosen = [c.strip() for c in text.split(",")]
    if chosen == [""] and own_files:  # --controllers "" beside a file of one's own: that one alone
        chosen = []
    if not (chosen or own_files) or chosen == [""]:  # "" leaves the shipped ones out: a file must come instead
        raise InputError(f"--controllers {text!r} leaves every shipped controller out, and no --controller-file "
                         f"gives one of your own: nothing to run")
    if any(c not in SHIPPED for c in chosen):
        raise InputError(f"--controllers {text!r}: each must be one of {', '.join(SHIPPED)}")
    for c in chosen:
        if SCENE_OF.get(c, scene_name(scene)) != scene_name(scene):
            raise InputError(f"--controllers {c}: its shipped filter is for {SCENE_OF[c]}; leave it out on {scene}")
        if c in NEEDS_FOUP and not foup:
            raise InputError(f"--controllers {c}: its design needs the FOUP's accelerometer, which {scene} has not; "
                             f"leave it out there")
    return chosen
