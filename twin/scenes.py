"""Scene lookup, loading and physical validation.

A scene is one of the MJCF files ``models/scene_*.xml`` (or any path to an MJCF file built the same way).
Loading refuses non-physical parameters with a one-line message naming the file and the value.
"""
from __future__ import annotations

from pathlib import Path

import mujoco
import numpy as np

from controllers.constants import SCENE_TF
from twin import names
from twin.errors import InputError, SceneError

MODELS_DIR = Path(__file__).resolve().parent.parent / "models"

#: short name -> (file name, one-line description, thesis equation of its X-axis transfer function)
SCENES: dict[str, tuple[str, str, str]] = {
    "hand_unit_x": ("scene_hand_unit_x.xml", "testbed + hand unit, X stinger only, no FOUP", SCENE_TF["hand_unit_x"]),
    "foup_x": ("scene_foup_x.xml", "testbed + hand unit + FOUP, X stinger only", SCENE_TF["foup_x"]),
    "foup_xy": ("scene_foup_xy.xml", "testbed + hand unit + FOUP, X and Y stingers", SCENE_TF["foup_xy"]),
}


def resolve_scene(scene: str | Path) -> Path:
    """Return the MJCF path of a scene given its short name (``foup_x``) or a file path."""
    name = str(scene)
    if name in SCENES:
        return MODELS_DIR / SCENES[name][0]
    path = Path(name)
    if path.suffix == ".xml":
        if not path.is_file():
            raise SceneError(f"{path}: scene file not found")
        return path.resolve()
    raise SceneError(f"unknown scene {name!r}: use one of {', '.join(SCENES)} or a path to an MJCF .xml file")


def scene_name(scene: str | Path) -> str:
    """Short name of a scene (``foup_x``) or the file stem for a user's own file."""
    path = resolve_scene(scene)
    for short, (fname, _, _) in SCENES.items():
        if path == (MODELS_DIR / fname).resolve():
            return short
    return path.stem.removeprefix("scene_")


def scene_file(scene: str | Path) -> dict[str, str]:
    """``{"scene_file": path}`` for a scene given by its file, for a result to say which file it ran (a calibrated
    copy keeps its scene's short name); ``{}`` for a shipped scene's short name."""
    return {} if str(scene) in SCENES else {"scene_file": str(resolve_scene(scene))}


def load_model(scene: str | Path, *, friction: bool = False) -> mujoco.MjModel:
    """Compile and validate a scene.

    Parameters
    ----------
    scene : str or Path
        Short name (``hand_unit_x``, ``foup_x``, ``foup_xy``) or path to an MJCF file.
    friction : bool
        Enable the linear-bearing Coulomb friction (``frictionloss``) that the scene files ship disabled. Off by
        default, as the files and ``oht-twin sweep`` have it; most scenarios and
        :func:`twin.closed_loop.run` given a scene name run with it on (the testbed as it is), so pass
        ``friction=True`` to compare with them.

    Raises
    ------
    SceneError
        Unknown scene, MJCF that does not compile, or a non-physical value.
    """
    path = resolve_scene(scene)
    try:
        model = mujoco.MjModel.from_xml_path(str(path))
    except ValueError as exc:  # MuJoCo's compiler error; keep it to one line
        raise SceneError(f"{path}: " + " ".join(str(exc).split())) from None
    validate_model(model, path)
    if friction:
        model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    return model


def _name(model: mujoco.MjModel, obj: mujoco.mjtObj, i: int) -> str:
    return mujoco.mj_id2name(model, obj, i) or f"#{i}"


def validate_model(model: mujoco.MjModel, path: str | Path) -> None:
    """Refuse non-physical parameters: mass <= 0, negative stiffness/damping/friction, stroke <= 0.

    Raises
    ------
    SceneError
        One line naming the file, the element and the value.
    """
    def fail(what: str, value: float, need: str) -> None:
        raise SceneError(f"{path}: {what} = {value:g} is not physical ({need})")

    checks = (
        (mujoco.mjtObj.mjOBJ_BODY, model.body_mass, "mass [kg]", lambda v: v > 0, "must be > 0", 1),
        (mujoco.mjtObj.mjOBJ_JOINT, model.jnt_stiffness, "stiffness [N/m]", lambda v: v >= 0, "must be >= 0", 0),
        (mujoco.mjtObj.mjOBJ_TENDON, model.tendon_stiffness, "stiffness [N/m]", lambda v: v >= 0, "must be >= 0", 0),
        (mujoco.mjtObj.mjOBJ_TENDON, model.tendon_damping, "damping [N s/m]", lambda v: v >= 0, "must be >= 0", 0),
    )
    for obj, values, label, ok, need, start in checks:
        for i in range(start, len(values)):
            v = float(np.ravel(values[i])[0])
            if not np.isfinite(v) or not ok(v):
                kind = obj.name.removeprefix("mjOBJ_").lower()
                fail(f"{kind} '{_name(model, obj, i)}' {label}", v, need)
    for j in range(model.njnt):
        d = model.dof_damping[model.jnt_dofadr[j]]
        if not np.isfinite(d) or d < 0:
            fail(f"joint '{_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)}' damping [N s/m]", d, "must be >= 0")
        f = model.dof_frictionloss[model.jnt_dofadr[j]]
        if not np.isfinite(f) or f < 0:
            fail(f"joint '{_name(model, mujoco.mjtObj.mjOBJ_JOINT, j)}' frictionloss [N]", f, "must be >= 0")
    for j in range(model.njnt):
        name = _name(model, mujoco.mjtObj.mjOBJ_JOINT, j)
        if names.is_moving_mass(name):
            lo, hi = model.jnt_range[j]
            if not model.jnt_limited[j] or not (lo < 0 < hi):
                fail(f"joint '{name}' stroke [m]", min(-lo, hi), "range must enclose 0: stroke > 0 both ways")
    for a in range(model.nu):
        name = _name(model, mujoco.mjtObj.mjOBJ_ACTUATOR, a)
        if names.is_coil(name) and model.actuator_gear[a, 0] <= 0:
            fail(f"actuator '{name}' force constant (gear) [N/A]", model.actuator_gear[a, 0], "must be > 0")
    if names.has(model, mujoco.mjtObj.mjOBJ_BODY, names.FOUP) and \
            not names.has(model, mujoco.mjtObj.mjOBJ_SENSOR, names.FOUP_ACC):
        raise SceneError(f"{path}: body '{names.FOUP}' has no '{names.FOUP_ACC}' accelerometer")


def has_foup(model: mujoco.MjModel) -> bool:
    """Whether the scene carries a FOUP (its body; a loaded scene then has its ``foup_acc`` accelerometer)."""
    return names.has(model, mujoco.mjtObj.mjOBJ_BODY, names.FOUP)


def require_foup(model: mujoco.MjModel, scene, purpose: str) -> None:
    """Refuse (``InputError``, one line naming ``scene`` and ``purpose``) a scene without a FOUP for a job on
    the FOUP's acceleration."""
    if not has_foup(model):
        raise InputError(f"scene {scene}: has no FOUP; {purpose}")


def driven_axes(model: mujoco.MjModel) -> str:
    """``"xy"`` if the scene has a Y actuation VCA, else ``"x"``."""
    return "xy" if names.has(model, mujoco.mjtObj.mjOBJ_ACTUATOR, names.disturbance("y")) else "x"


def require_loop(model: mujoco.MjModel, scene, axes: str) -> None:
    """A closed loop needs, per axis, the actuation VCA that disturbs and the control VCA that answers
    (:class:`InputError` naming the first one missing, before any work)."""
    for a in axes:
        for name in (names.disturbance(a), names.control(a)):
            if not names.has(model, mujoco.mjtObj.mjOBJ_ACTUATOR, name):
                raise InputError(f"scene {scene}: has no {name} actuator; a closed loop needs {names.disturbance(a)} "
                                 f"and {names.control(a)} (models/README.md)")


def disturbance_range_a(model: mujoco.MjModel, axes: str) -> np.ndarray:
    """The actuation VCAs' current range per axis, ``(len(axes), 2)`` rows of (low, high) [A]."""
    return np.array([model.actuator_ctrlrange[model.actuator(names.disturbance(a)).id] for a in axes])


def home_qpos(model: mujoco.MjModel) -> np.ndarray:
    """``qpos`` of the ``home`` keyframe (the settled rest state)."""
    key = mujoco.mj_name2id(model, mujoco.mjtObj.mjOBJ_KEY, names.HOME)
    if key < 0:
        raise SceneError(f"scene has no keyframe '{names.HOME}' (oht-twin calibrate SCENE fits a shipped scene and writes it)")
    return model.key_qpos[key].copy()
