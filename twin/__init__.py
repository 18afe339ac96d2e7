"""oht-twin: MuJoCo digital twin of the MIT OHT hand-unit / FOUP vibration-suppression testbed.

Three floors, each building on the one below it:

- :mod:`twin` itself, the twin: scenes (``models/``), their parameters, rest state, linearization, sensors,
  the twin as a plant, the closed-loop runner, calibration, comparison, identification, ILC runs,
  recordings, files, errors, metrics, the control VCA and the command line;
- :mod:`twin.design`, controller design on the twin (tunings, the LQG's plant, the shaped DOBC's filter);
- :mod:`twin.studies`, one study per scenario (``scenarios/NAME.py`` runs ``twin.studies.NAME``).

Below all three: :mod:`controllers` and :mod:`sysid`, which never import the twin or MuJoCo.
"""
from twin.errors import SceneError
from twin.scenes import SCENES, load_model, resolve_scene

__all__ = ["SCENES", "SceneError", "load_model", "resolve_scene"]
