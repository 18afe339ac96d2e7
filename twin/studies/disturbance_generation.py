"""Disturbance current generation as in section 3.3 (Figure 3-10): an OHT acceleration reference, the
iterative learning control that finds the actuation-VCA current reproducing it, and its open-loop replay
(:mod:`twin.learn_disturbance`).

Without a measured reference, a seeded synthetic one is generated for the scene's driven axes and written
beside the results (``reference_acc.csv``) and learnt as the chapter-4 scenarios learn it: with the bearing friction
on, unconditioned (the generator's reference is conditioned by construction), so the same ``seed`` gives their
current. Given back as ``reference_csv``, the file is a record and is conditioned first.
"""
from __future__ import annotations

import tempfile
from dataclasses import dataclass
from pathlib import Path

from sysid.csvio import current_csv_text, reference_csv_text
from sysid.reference import oht_reference
from twin import disturbance_cache
from twin import learn_disturbance as ld
from twin.io import save_figure, write_atomic, write_results
from twin.scenes import driven_axes, load_model, scene_name

NAME = "disturbance_generation"


@dataclass
class Result:
    """The ILC's setup and run (:func:`twin.learn_disturbance.run_ilc`) and ``results.json``'s content."""

    name: str
    method: str
    setup: ld.ILCSetup
    run: dict
    report: dict


@dataclass
class Request:
    """A checked request: the ILC's setup and, for a synthetic reference, its CSV text (written beside the
    results)."""

    setup: ld.ILCSetup
    reference_csv: str | Path | None
    reference_text: str | None


def prepare(scene, *, reference_csv: str | Path | None = None, seed: int = 0,
            method: str = "acceleration") -> Request:
    """Check the scene, the method and the reference before any work (bad input raises ``InputError``).

    Parameters
    ----------
    scene : str or Path
        Short name or MJCF path.
    reference_csv : str or Path, optional
        A measured CSV ``time_s,acc_x_mps2[,acc_y_mps2]`` [s, m/s^2]; default a synthetic OHT reference.
    seed : int
        Seed of the synthetic reference.
    method : {"acceleration", "displacement"}
        The ILC of section 3.3 or of Appendix D.
    """
    if reference_csv is not None:
        return Request(ld.prepare_ilc(scene, reference_csv, method=method), reference_csv, None)
    t, acc = oht_reference(seed, axes=driven_axes(load_model(scene)))
    text = reference_csv_text(t, acc)
    with tempfile.TemporaryDirectory() as tmp:
        setup = ld.prepare_ilc(scene, write_atomic(Path(tmp) / "reference_acc.csv", text), method=method,
                               condition=False)
    return Request(setup, None, text)


def study(request: Request, out: Path, *, progress: bool = True) -> Result:
    """Learn the disturbance current of the request (``progress``: the ILC's bar); a synthetic reference is
    written to ``out / "reference_acc.csv"`` first, so that the reference is at hand."""
    setup = request.setup
    ref = request.reference_csv
    if ref is None:
        ref = write_atomic(out / "reference_acc.csv", request.reference_text)
    name = scene_name(setup.scene)
    run = ld.run_ilc(setup, progress=progress)
    disturbance_cache.store(setup, run["result"].current_a)  # as `oht-twin ilc`: a scenario on it reads it back
    report = {**ld.ilc_report(run, name), "reference_csv": str(ref), "partial": False}
    return Result(name, setup.method, setup, run, report)


def save(s: Result, out: Path) -> None:
    """``current.csv`` (``time_s,current_x_A[,current_y_A]``), ``ilc.png`` and ``results.json`` into ``out``."""
    write_atomic(out / "current.csv", current_csv_text(s.setup.record_time(), s.run["result"].current_a))
    save_figure(ld.ilc_figure(s.run, f"{s.name}: {s.method} ILC"), out / "ilc.png")
    write_results(out / "results.json", s.report)


def print_summary(s: Result) -> None:
    """Per axis: the replay's NRMSE in the 1-30 Hz band, its peak error [%] and the hand unit's peak [um]."""
    for a, m in s.report["open_loop_replay"].items():
        print(f"{a}: NRMSE 1-30 Hz {m['nrmse_1_30hz']:.3f}, peak {100 * m['peak_error']:+.1f} %, hand unit "
              f"{1e6 * m['hand_unit_peak_m']:.0f} um")
