"""oht-twin: MuJoCo digital twin of the MIT OHT hand-unit / FOUP vibration-suppression testbed.

The physics lives in ``models/`` (MJCF); this package loads it, validates it, settles it, linearizes it
and compares it with the thesis' transfer functions and the lumped model of Figure 3-1.
"""
from twin.scenes import SCENES, SceneError, load_model, resolve_scene

__all__ = ["SCENES", "SceneError", "load_model", "resolve_scene"]
