"""Multi-axis system, X disturbed only, X and Y DOBCs (Figure 4-11).

The study of :mod:`twin.studies.foup_dobc` on ``scene_foup_xy``, beside the thesis' peaks (section 4.3).
"""
from __future__ import annotations

from pathlib import Path

import mujoco

from controllers.dobc import PIGains
from twin.disturbance import Disturbance
from twin.studies import foup_dobc
from twin.studies.foup_dobc import Result, controllers_for_gains, print_summary, save

__all__ = ["NAME", "SCENE", "Result", "controllers_for_gains", "print_summary", "save", "study"]

NAME = "foup_xy_x_only"
SCENE = "foup_xy"


def study(model: mujoco.MjModel, dist: Disturbance, out: Path, *, gains: PIGains | None = None,
          progress: bool = True) -> Result:
    """Open loop, twin DOBC and the thesis' recipe on ``dist`` (:func:`twin.studies.foup_dobc.study`)."""
    return foup_dobc.study(model, dist, out, scene=SCENE, name=NAME, figure="4-11", x_only=True, gains=gains,
                           progress=progress)
