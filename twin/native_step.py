"""MuJoCo's own ``mj_step``, callable from compiled (numba) loops.

A closed loop that calls ``mujoco.mj_step`` from Python pays the interpreter's dispatch on every 10 kHz sample
(~3 us of a ~9 us step on this model). The ``mujoco`` package ships its C library (``libmujoco``), the same one
its bindings call; :data:`MJ_STEP` hands its ``mj_step`` to numba as a first-class function
(``numba.types.WrapperAddressProtocol``), so a compiled loop steps the raw ``mjModel`` / ``mjData`` (their
addresses: ``MjModel._address``, ``MjData._address``) with no Python per sample. The step is the same C
function on the same structs as ``mujoco.mj_step``: results are bit-identical. The function is an argument of
the compiled loop, not a constant in it, so the loop's machine code is cached on disk like the other kernels.

One difference from ``mujoco.mj_step``: an engine error (``mju_error``, e.g. an arena too small for a scene's
contacts) raises ``mujoco.FatalError`` through the bindings, but from a compiled loop MuJoCo's default handler
prints it and ends the process. The shipped scenes have their contacts off.

:func:`play` is the open loop on it: a current played into one simulation, its readings kept, for a plant
(:class:`twin.plant.TwinPlant`) that is played whole references.

:data:`MJ_STEP` is None where the library is not found; callers then step from Python.
"""
from __future__ import annotations

import ctypes
import glob
import os

import mujoco
import numba.experimental.function_type  # noqa: F401  (registers how numba types a WrapperAddressProtocol)
from numba import types

from twin.jit import kernel

__all__ = ["MJ_STEP", "library_path", "play"]


def library_path() -> str | None:
    """The C library of the installed ``mujoco`` package (the one its bindings load), or None."""
    folder = os.path.dirname(mujoco.__file__)
    for pattern in (f"libmujoco.so.{mujoco.__version__}", "libmujoco.so*", f"libmujoco.{mujoco.__version__}.dylib",
                    "libmujoco*.dylib", "mujoco.dll"):
        found = sorted(glob.glob(os.path.join(folder, pattern)))
        if found:
            return found[0]
    return None


class _Step(types.WrapperAddressProtocol):
    """``void mj_step(const mjModel*, mjData*)``, its pointers passed as integers."""

    def __init__(self, function):
        self._function = function  # keeps the library loaded while the address is in use
        self._address = ctypes.cast(function, ctypes.c_void_p).value

    def __wrapper_address__(self) -> int:
        return self._address

    def signature(self):
        return types.void(types.intp, types.intp)


def _load() -> _Step | None:
    path = library_path()
    if path is None:
        return None
    try:
        function = ctypes.CDLL(path).mj_step
    except (OSError, AttributeError):
        return None
    function.argtypes, function.restype = [ctypes.c_void_p, ctypes.c_void_p], None
    return _Step(function)


#: ``mj_step`` for compiled loops (None: not available here)
MJ_STEP = _load()


@kernel
def play(step, mp, dp, u, ctrl_idx, ctrl, src, out_idx, y, read_first):  # pragma: no cover - compiled
    """An open loop on one simulation: for each sample ``k``, ``u[k]`` into ``ctrl[ctrl_idx]`` and the physics
    step ``step(mp, dp)`` (:data:`MJ_STEP`), ``src[out_idx]`` read into ``y[k]`` before the step
    (``read_first``: a state such as ``qpos``) or after it (sensor data, computed at the sample time before the
    state is integrated). What a Python loop around ``mujoco.mj_step`` does, without the interpreter per sample."""
    for k in range(u.shape[0]):
        for j in range(ctrl_idx.shape[0]):
            ctrl[ctrl_idx[j]] = u[k, j]
        if read_first:
            for i in range(out_idx.shape[0]):
                y[k, i] = src[out_idx[i]]
        step(mp, dp)
        if not read_first:
            for i in range(out_idx.shape[0]):
                y[k, i] = src[out_idx[i]]
