"""Atomic output files, run folders, and results kept when a run is interrupted."""
from __future__ import annotations

import contextlib
import io as _io
import json
import os
import tempfile
import time
from pathlib import Path

from sysid.progress import progress_bar
from twin.errors import DivergenceError, OutputError
from twin.metrics import peaks
from twin.result_units import with_units

#: what a run's result file says from the moment its folder is taken until the run writes it whole: a folder whose
#: run was interrupted or killed while writing its files then cannot pass for a finished run (an earlier one's
#: result file among this one's figures, say)
UNFINISHED = {"partial": True, "stopped": "the run writing this folder has not finished (if no run is under way: it "
                                          "was stopped or killed before it wrote its results)"}


def run_dir(out: str | Path | None, name: str, result: str | None = "results.json") -> Path:
    """Create (or accept) the output folder; default ``runs/<name>-<timestamp>/``. Checked before any work. The
    run's result file ``result`` (None: a command of one file) says :data:`UNFINISHED` until the run writes it."""
    path = Path(out) if out else Path("runs") / f"{name}-{time.strftime('%Y%m%d-%H%M%S')}"
    if path.exists() and not path.is_dir():
        raise OutputError(f"{path}: is a file, not an output folder")
    earlier = sorted(p.name for p in path.iterdir() if not p.name.startswith(".")) if path.is_dir() else []
    try:
        path.mkdir(parents=True, exist_ok=True)
        probe = tempfile.NamedTemporaryFile(dir=path, prefix=".probe", delete=True)
        probe.close()
    except OSError as exc:
        raise OutputError(f"{path}: output folder is not writable ({exc.strerror or exc})") from None
    if earlier:  # files of another run stay beside this one's: say so, rather than mix them silently
        shown = ", ".join(earlier[:4]) + (", ..." if len(earlier) > 4 else "")
        print(f"note: {path} already holds {len(earlier)} file{'s' * (len(earlier) != 1)} ({shown}); this run "
              f"replaces those of the same name")
    if result is not None:
        write_json(path / result, UNFINISHED)
    return path


def _file_mode() -> int:
    """The mode a plain ``open(path, "w")`` gives a new file: 0o666 less the process's umask."""
    mask = os.umask(0)
    os.umask(mask)
    return 0o666 & ~mask


#: mode of every file written (mkstemp's own 0o600 would hide results from the user's group)
FILE_MODE = _file_mode()


def write_atomic(path: Path, data: bytes | str) -> Path:
    """Write ``data`` to ``path`` through a temporary file in the same folder and a rename; the file gets the
    mode an ordinary write would (:data:`FILE_MODE`)."""
    path = Path(path)
    fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=f".{path.name}.", suffix=".tmp")
    try:
        os.fchmod(fd, FILE_MODE)
        with os.fdopen(fd, "wb") as fh:
            fh.write(data.encode() if isinstance(data, str) else data)
        os.replace(tmp, path)
    finally:
        if os.path.exists(tmp):
            os.unlink(tmp)
    return path


def write_json(path: Path, obj) -> Path:
    return write_atomic(path, json.dumps(obj, indent=2, sort_keys=False) + "\n")


def write_results(path: Path, result: dict) -> Path:
    """A result file (``results.json``, ``fit.json``, ...): :func:`write_json` of ``result`` with its ``units``
    block first (:func:`twin.result_units.with_units`)."""
    return write_json(path, with_units(result))


def pyplot():
    """matplotlib's pyplot on the Agg backend (figures go to files); imported on first use, as it is heavy."""
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt

    return plt


def save_figure(fig, path: Path) -> Path:
    """Save a matplotlib figure atomically as PNG, then close it (pyplot keeps every open figure: a process that
    runs many studies would otherwise hold them all)."""
    buf = _io.BytesIO()
    fig.savefig(buf, format="png", dpi=110)
    pyplot().close(fig)
    return write_atomic(path, buf.getvalue())


@contextlib.contextmanager
def partial_on_stop(path: Path, what: str, kept=None):
    """Inside: long work whose results go to ``path`` (JSON). If it is interrupted, diverges or loses the
    reader of its output (a closed pipe), ``path`` gets ``{..., "stopped": ..., "partial": true}`` so the folder
    says what happened, and the exception goes on. ``kept()``, if given, returns what was finished (merged in
    first)."""
    try:
        yield
    except (KeyboardInterrupt, DivergenceError, BrokenPipeError) as exc:
        why = ("the reader of its output left (a closed pipe)" if isinstance(exc, BrokenPipeError)
               else str(exc) or "interrupted")
        write_results(path, {**(kept() if kept is not None else {}), "stopped": f"{what}: {why}", "partial": True})
        raise


def run_each(makers: dict, out: Path, extra: dict, *, progress: bool = False) -> dict:
    """Run ``makers`` (name -> callable returning a :class:`twin.closed_loop.Run`) in order; ``progress``: a bar
    over the runs, naming the one under way (a long record's runs take tens of seconds each).

    If one diverges or the user interrupts, ``out / "results.json"`` gets the peaks of the runs finished so
    far, ``"partial": true`` and what stopped it, and the exception goes on (the CLI reports it).
    """
    runs: dict = {}
    with progress_bar(total=len(makers), desc="closed-loop runs", unit="run", enabled=progress, leave=False) as bar:
        for name, make in makers.items():
            bar.set_postfix_str(name)
            with partial_on_stop(out / "results.json", name, lambda: {"runs": {k: peaks(r) for k, r in runs.items()},
                                                                      **extra}):
                runs[name] = make()
            bar.update(1)
    return runs


def time_label(record_start_s: float = 0.0) -> str:
    """The time axis of a run on a disturbance: ``time [s]``, and where its reference starts when the learnt
    current begins before it (:attr:`twin.disturbance.Disturbance.record_start_s`)."""
    if record_start_s <= 0:
        return "time [s]"
    return f"time [s] (the reference from {record_start_s:g} s)"


def finish_time_grid(fig, grid, fontsize: int = 7):
    """The common end of a rows-by-columns figure of time series: grids, a legend on each top panel, the
    time label under the bottom row, tight layout. Returns ``fig``."""
    for row in grid:
        for ax in row:
            ax.grid(True, alpha=0.3)
    for ax in grid[0]:
        ax.legend(fontsize=fontsize)
    for ax in grid[-1]:
        ax.set_xlabel("time [s]")
    fig.tight_layout()
    return fig


def plot_stroke(ax, runs: dict, axis: int, stroke_m: float, styles=("k-", "r-", "y-", "b-", "g-")):
    """The magnet stroke [mm] of ``runs`` (name -> :class:`twin.closed_loop.Run`) on ``axis`` against its end
    stops at +-``stroke_m`` [m]: the quantity that limits every controller, beside the signals it protects."""
    for (name, r), style in zip(runs.items(), styles):
        ax.plot(r.t, r.moving_mass[:, axis] * 1e3, style, lw=0.8, label=name.replace("_", " "))
    for v in (stroke_m, -stroke_m):
        ax.axhline(v * 1e3, color="k", ls="--", lw=0.8)
    ax.set_ylim(-1.15 * stroke_m * 1e3, 1.15 * stroke_m * 1e3)
    ax.set_ylabel("magnet stroke [mm] (--: end stops)")
