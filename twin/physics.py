"""A twin scene as a ``dm_control`` Physics: the naming contract behind named accessors.

:class:`Physics` is a :class:`dm_control.mujoco.Physics` whose accessors speak in the scene's quantities
(hand-unit position, moving-mass stroke, accelerations, stinger force, coil currents) per driven axis, the
names resolved through :mod:`twin.names`; everything of dm_control (``named`` indexing, ``step``,
``copy``, ``render``, ``reset_context``) stays available. It is meant for scripts, tests and inspection,
not for hot loops: a closed loop resolves its indices once (:class:`twin.names.Indices`).

Two choices differ from dm_control's defaults, so that the view agrees with :mod:`twin.plant` and
:mod:`twin.closed_loop`:

- ``step()`` is a plain ``mj_step`` (``legacy_step = False``). MuJoCo computes the sensors before it
  integrates, so after a step the readings describe the state at the start of that step, with the
  currents applied during it.
- A reset recomputes the forward dynamics with the actuators on. dm_control switches actuation off for
  that pass, which here would also drop the stingers (passive actuators): the stinger force would read 0
  and the accelerometers would read the cables' unbalanced pull.

Readings are MuJoCo's exact values; the DAQ's quantization, noise and delay are
:class:`twin.sensors.MeasurementModel`'s business.
"""
from __future__ import annotations

import os
import sys
from collections.abc import Mapping, Sequence
from pathlib import Path
from typing import NamedTuple

import mujoco
import numpy as np

from twin import names
from twin.errors import InputError, SceneError
from twin.scenes import driven_axes, has_foup, load_model

# dm_control picks an OpenGL renderer when it is imported; with no screen its first choice (GLFW) only warns
# that there is none. The twin never renders through dm_control, so a headless Linux session goes without a
# renderer unless the user chose one (MUJOCO_GL=egl, osmesa or glfw).
if sys.platform.startswith("linux") and not (os.environ.get("DISPLAY") or os.environ.get("WAYLAND_DISPLAY")):
    os.environ.setdefault("MUJOCO_GL", "disable")

from dm_control.mujoco import engine, wrapper  # noqa: E402  (after choosing the renderer)

__all__ = ["Coils", "Physics"]

#: per-axis values of a set of currents: an array in the order of ``Physics.axes`` or a dict axis -> value
CurrentLike = Sequence[float] | np.ndarray | Mapping[str, float]


class Coils(NamedTuple):
    """One value (or row) per driven axis for each kind of VCA coil."""

    control: np.ndarray
    """control VCAs (``control_<axis>``)"""
    disturbance: np.ndarray
    """actuation VCAs (``disturbance_<axis>``)"""


class Physics(engine.Physics):
    """A twin scene's MuJoCo model and state with named accessors per driven axis.

    Build it with :meth:`from_scene` (a validated scene, started at ``home``) or with dm_control's
    constructors (``from_xml_path``, :meth:`from_model`), which start at ``qpos0``.

    Accessors that take ``axis`` return a float for one axis (``"x"`` or ``"y"``, a driven axis of the
    scene) and, for ``axis=None``, an array with one entry per axis of :attr:`axes`. Simulated time and
    step are dm_control's methods: ``time()`` [s], ``timestep()`` [s].
    """

    legacy_step = False

    # --- construction and state ------------------------------------------------------------------------

    @classmethod
    def from_scene(cls, scene: str | Path, *, friction: bool = False) -> "Physics":
        """Load and validate a scene (:func:`twin.scenes.load_model`) and start it at ``home``.

        Parameters
        ----------
        scene : str or Path
            Short name (``hand_unit_x``, ``foup_x``, ``foup_xy``) or path to an MJCF file.
        friction : bool
            Enable the actuation-VCA bearing friction the scene files ship disabled.

        Raises
        ------
        SceneError
            Unknown scene, MJCF that does not compile, or a non-physical value.
        """
        physics = cls.from_model(load_model(scene, friction=friction))
        if names.has(physics.model.ptr, mujoco.mjtObj.mjOBJ_KEY, names.HOME):
            physics.reset_to_home()
        return physics

    @classmethod
    def from_model(cls, model: mujoco.MjModel | wrapper.MjModel) -> "Physics":
        """Wrap a compiled model with a fresh state at ``qpos0``.

        Parameters
        ----------
        model : mujoco.MjModel or dm_control.mujoco.wrapper.MjModel
            Shared, not copied: a change to ``physics.model`` (``opt``, parameters) changes ``model``.
            Use ``copy.deepcopy(model)`` first for a private one.
        """
        if isinstance(model, mujoco.MjModel):
            model = wrapper.MjModel(model)
        return super().from_model(model)

    def reset(self, keyframe_id: int | None = None) -> None:
        """Reset the state (to keyframe ``keyframe_id`` if given) and recompute every derived quantity,
        the passive stingers' force included."""
        super().reset(keyframe_id)
        self.forward()

    def after_reset(self) -> None:
        """Recompute every derived quantity after the state was set (actuators on: see the module notes)."""
        self.forward()

    def reset_to_home(self) -> None:
        """Reset to the ``home`` keyframe: the scene's static rest with zero currents.

        Raises
        ------
        SceneError
            The scene has no ``home`` keyframe.
        """
        if not names.has(self.model.ptr, mujoco.mjtObj.mjOBJ_KEY, names.HOME):
            raise SceneError(f"scene has no keyframe '{names.HOME}' (oht-twin calibrate SCENE fits a shipped scene and writes it)")
        self.reset(self.model.ptr.key(names.HOME).id)

    # --- what the scene has ----------------------------------------------------------------------------

    @property
    def axes(self) -> str:
        """The driven axes, ``"x"`` or ``"xy"``: the order of every per-axis array."""
        return driven_axes(self.model.ptr)

    @property
    def has_foup(self) -> bool:
        """Whether the scene carries a FOUP (and its ``foup_acc`` accelerometer)."""
        return has_foup(self.model.ptr)

    def _axes(self, axis: str | None) -> str:
        axes = self.axes
        if axis is None:
            return axes
        if not isinstance(axis, str) or len(axis) != 1 or axis not in axes:
            raise InputError(f"axis {axis!r} is not driven in this scene: use one of {', '.join(axes)}")
        return axis

    @staticmethod
    def _shaped(values: np.ndarray, axis: str | None):
        return values.copy() if axis is None else values[0].copy() if values.ndim > 1 else float(values[0])

    # --- readings --------------------------------------------------------------------------------------

    def _scalar_sensor(self, sensor, axis: str | None):
        axes = self._axes(axis)
        return self._shaped(np.asarray(self.named.data.sensordata[[sensor(a) for a in axes]]), axis)

    def _triaxial_sensor(self, sensor: str, axis: str | None):
        axes = self._axes(axis)
        reading = self.named.data.sensordata[sensor]
        return self._shaped(np.array([reading[names.component(a)] for a in axes]), axis)

    def hand_unit_position(self, axis: str | None = None):
        """Hand unit against the ground, as the actuation VCA's encoder reads it (``hand_unit_pos_<axis>``)
        [m]."""
        return self._scalar_sensor(names.hand_unit_pos, axis)

    def stroke(self, axis: str | None = None):
        """Control VCA magnet relative to the hand unit (``moving_mass_pos_<axis>``) [m]."""
        return self._scalar_sensor(names.moving_mass_pos, axis)

    def disturbance_force(self, axis: str | None = None):
        """Stinger force, positive in compression (``disturbance_force_<axis>``) [N]."""
        return self._scalar_sensor(names.disturbance_force, axis)

    def hand_unit_acceleration(self, axis: str | None = None):
        """Hand-unit accelerometer (``hand_unit_acc``) along the driven axes, in its own frame [m/s^2].

        A DC accelerometer: at rest it reads gravity's share along its axes, which tilt with the hand unit
        (tens of microradians at ``home``, where the driven axes read below 1e-3 m/s^2).
        """
        return self._triaxial_sensor(names.HAND_UNIT_ACC, axis)

    def foup_acceleration(self, axis: str | None = None):
        """FOUP accelerometer (``foup_acc``) along the driven axes, in its own frame [m/s^2].

        Raises
        ------
        SceneError
            The scene has no FOUP.
        """
        if not self.has_foup:
            raise SceneError(f"scene has no FOUP: no '{names.FOUP_ACC}' accelerometer")
        return self._triaxial_sensor(names.FOUP_ACC, axis)

    # --- coil currents ---------------------------------------------------------------------------------

    def _current_values(self, values: CurrentLike, kind: str) -> dict[str, float]:
        """Check one kind's currents before anything is written: axis -> finite value [A]."""
        axes = self.axes
        if isinstance(values, Mapping):
            unknown = [a for a in values if not (isinstance(a, str) and len(a) == 1 and a in axes)]
            if unknown:
                raise InputError(f"{kind} current: axis {unknown[0]!r} is not driven in this scene: "
                                 f"use one of {', '.join(axes)}")
            pairs = list(values.items())
        else:
            try:
                array = np.asarray(values, dtype=float)
            except (TypeError, ValueError):
                raise InputError(f"{kind} current [A] must be numbers, got {values!r}") from None
            if array.shape != (len(axes),):
                raise InputError(f"{kind} current [A] must be one value per driven axis ({', '.join(axes)}), "
                                 f"got shape {array.shape}")
            pairs = list(zip(axes, array))
        out = {}
        for a, v in pairs:
            try:
                v = float(v)
            except (TypeError, ValueError):
                raise InputError(f"{kind} current [A] along {a} must be a number, got {v!r}") from None
            if not np.isfinite(v):
                raise InputError(f"{kind} current [A] along {a} must be finite, got {v}")
            out[a] = v
        return out

    def set_currents(self, control: CurrentLike | None = None, disturbance: CurrentLike | None = None) -> None:
        """Set coil currents for the next steps; a kind left ``None`` (or an axis missing from a dict) keeps
        its current value.

        Parameters
        ----------
        control, disturbance : array_like or dict, optional
            Control-VCA / actuation-VCA coil currents [A]: one value per axis of :attr:`axes`, or a dict
            axis -> value. MuJoCo clamps them to :meth:`current_limits` when it steps.

        Raises
        ------
        InputError
            Wrong shape, an axis the scene does not drive, or a non-finite value; nothing is written then.
        """
        checked = [(actuator, self._current_values(values, kind))
                   for kind, actuator, values in (("control", names.control, control),
                                                  ("disturbance", names.disturbance, disturbance))
                   if values is not None]
        for actuator, values in checked:
            if values:
                self.named.data.ctrl[[actuator(a) for a in values]] = list(values.values())

    def currents(self) -> Coils:
        """The coil currents set now, one per axis of :attr:`axes` [A]."""
        axes = self.axes
        return Coils(*(np.array(self.named.data.ctrl[[kind(a) for a in axes]])
                       for kind in (names.control, names.disturbance)))

    def current_limits(self, axis: str | None = None) -> Coils:
        """Coil current ranges ``(low, high)`` [A]: per axis rows for ``axis=None``, else one row."""
        axes = self._axes(axis)
        return Coils(*(self._shaped(np.array(self.named.model.actuator_ctrlrange[[kind(a) for a in axes]]), axis)
                       for kind in (names.control, names.disturbance)))

    def force_constants(self, axis: str | None = None) -> Coils:
        """Coil force constants, the actuators' gear [N/A]; a positive current pushes along ``+axis``."""
        axes = self._axes(axis)
        return Coils(*(self._shaped(np.array(self.named.model.actuator_gear[[kind(a) for a in axes]])[:, 0], axis)
                       for kind in (names.control, names.disturbance)))

    def stroke_limits(self, axis: str | None = None) -> np.ndarray:
        """End stops ``(low, high)`` of the control VCA magnets relative to the hand unit [m]: per axis rows
        for ``axis=None``, else one row."""
        axes = self._axes(axis)
        return self._shaped(np.array(self.named.model.jnt_range[[names.moving_mass(a) for a in axes]]), axis)
