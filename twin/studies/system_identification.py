"""System identification as in section 3.2 (Figures 3-3 to 3-8), one scene after another: the lock-in sweep,
the transfer-function fit and its time-domain check (:mod:`twin.identify`).

Each scene's frequency response, Bode and validation figures are written as soon as it is done, with
``results.json`` so far (``"partial": true`` until the last scene), so an interrupted run keeps what it has.
"""
from __future__ import annotations

from dataclasses import dataclass, field
from pathlib import Path

from twin import identify
from twin.identify import SweepSetup
from twin.io import save_figure, write_atomic, write_results
from twin.scenes import SCENES, scene_name

NAME = "system_identification"


@dataclass
class Result:
    """``results.json``'s content: bearing friction on or off and, per scene, :func:`twin.identify.fit_report`."""

    friction: bool
    scenes: dict[str, dict] = field(default_factory=dict)

    def results(self, partial: bool) -> dict:
        return {"friction": self.friction, "scenes": self.scenes, "partial": partial}


def prepare(scenes: list[str] | None = None, *, friction: bool = True,
            timestep_s: float | None = None) -> list[SweepSetup]:
    """Check every sweep before any is run (:func:`twin.identify.prepare_sweep`).

    Parameters
    ----------
    scenes : list of str, optional
        Scenes to identify (short names or MJCF paths); default all three.
    friction : bool
        Bearing friction on (the testbed as measured).
    timestep_s : float, optional
        Physics step of the sweeps [s]; default the scene's.
    """
    return [identify.prepare_sweep(s, friction=friction, timestep=timestep_s) for s in scenes or list(SCENES)]


def study(setups: list[SweepSetup], out: Path, *, friction: bool, done=None, progress: bool = True) -> Result:
    """Sweep, fit and check each of ``setups`` in turn (``progress``: the sweeps' bars); each scene's files and
    ``results.json`` so far go to ``out`` when it is done, then ``done(name, report)`` is called, if given."""
    result = Result(friction)
    for setup in setups:
        name = scene_name(setup.scene)
        ident = identify.identify(setup, progress=progress)
        report = identify.fit_report(ident)
        save_scene(ident, name, out)
        result.scenes[name] = report
        write_results(out / "results.json", result.results(partial=True))
        if done is not None:
            done(name, report)
    return result


def save_scene(ident: dict, name: str, out: Path) -> None:
    """One scene's ``frf_<name>.csv``, ``bode_<name>.png`` and ``validation_<name>.png`` into ``out``."""
    write_atomic(out / f"frf_{name}.csv", identify.frf_csv(ident["sweep"]))
    save_figure(identify.bode_figure(ident, f"{name}: lock-in sweep and fit"), out / f"bode_{name}.png")
    save_figure(identify.validation_figure(ident["validation"], name), out / f"validation_{name}.png")


def save(s: Result, out: Path) -> None:
    """The finished ``results.json`` into ``out``."""
    write_results(out / "results.json", s.results(partial=False))


def print_scene(name: str, report: dict) -> None:
    """A scene's fit: its resonances and anti-resonances [Hz] (the fitted curve's peaks and dips, as the docs
    quote them), phase lag and the model's lead [deg], NRMSE; then, labelled apart, the fitted factors'
    undamped natural frequencies."""
    feats = report["features"]["fit"]
    print(f"{name}: resonances {', '.join(f'{v:.2f}' for v in feats['resonances_hz'])} Hz, anti-resonances "
          f"{', '.join(f'{v:.2f}' for v in feats['antiresonances_hz'])} Hz, phase lag {report['phase_lag_deg']:.1f} "
          f"deg, model lead {report['validation']['lead_deg']:.1f} deg, NRMSE {report['validation']['nrmse']:.3f}")
    print(f"  fitted factors (undamped natural frequencies, not the curve's extrema): poles "
          f"{', '.join(f'{v:.3f}' for v in report['poles_hz'])} Hz, zeros "
          f"{', '.join(f'{v:.3f}' for v in report['zeros_hz'])} Hz")
