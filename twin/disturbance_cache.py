"""A disk cache of ILC-learnt disturbance currents: a reference is learnt once, then read back bit for bit.

Every scenario run on a synthetic reference (or a ``--reference-acc`` CSV) first learns the actuation-VCA
current that reproduces it (:func:`twin.learn_disturbance.run_ilc`, 2-5 s per synthetic reference on ``foup_xy``, about 10 s for a
5 s record learnt with the friction on).
The ILC is deterministic, so its current is kept on disk under a key that covers everything it depends
on: the compiled scene (every parameter, as MuJoCo serializes it), the reference on the scene's grid, the
method, iteration count, lead-in and run-out, the MuJoCo / NumPy / SciPy versions and the source of
``controllers``, ``sysid`` and the twin's core floor (any edit of that code makes a new key). A cached current is
the same bytes the ILC returned, so a run on it is the run without the cache.

Where: ``$OHT_TWIN_CACHE`` if set (``off`` disables the cache), else ``$XDG_CACHE_HOME/oht-twin`` or
``~/.cache/oht-twin``; files ``ilc-<key>.npz``, written atomically. An unreadable or mismatching file is
learnt again and replaced; an unwritable folder only means no cache. ``rm -rf`` the folder to clear it.
"""
from __future__ import annotations

import functools
import hashlib
import os
import tempfile
import zipfile
from pathlib import Path

import mujoco
import numpy as np
import scipy

from twin import learn_disturbance

#: bump when the stored layout changes
FORMAT = "oht-twin ILC current v1"
ENV = "OHT_TWIN_CACHE"


def cache_dir() -> Path | None:
    """The cache folder, or None when ``$OHT_TWIN_CACHE`` is ``off`` (or ``0``, ``false``, ``no``)."""
    env = os.environ.get(ENV)
    if env is not None:
        return None if env.strip().lower() in ("off", "0", "false", "no") else Path(env).expanduser()
    base = os.environ.get("XDG_CACHE_HOME") or Path.home() / ".cache"
    return Path(base) / "oht-twin"


@functools.lru_cache(maxsize=1)
def _code_digest() -> str:
    """SHA-256 over the source the learnt current depends on (once per process): ``controllers``, ``sysid``
    and the twin's core floor; controller design and the studies sit above the ILC and cannot change it."""
    root = Path(__file__).resolve().parent.parent
    h = hashlib.sha256()
    files = [*(root / "controllers").rglob("*.py"), *(root / "sysid").rglob("*.py"), *(root / "twin").glob("*.py")]
    for f in sorted(files):
        h.update(f.relative_to(root).as_posix().encode())
        h.update(f.read_bytes())
    return h.hexdigest()


def _model_bytes(model) -> bytes:
    buf = np.zeros(mujoco.mj_sizeModel(model), dtype=np.uint8)
    mujoco.mj_saveModel(model, None, buf)
    return buf.tobytes()


def key(setup) -> str:
    """The cache key (hex SHA-256) of a :class:`twin.learn_disturbance.ILCSetup`."""
    h = hashlib.sha256()
    # the lead-in and run-out: where the record sits on the grid (a tapered record starts and ends with zeros too)
    for part in (FORMAT, setup.axes, setup.method, str(setup.iterations), str(setup.model_update), repr(setup.lead_s),
                 repr(setup.tail_s), mujoco.__version__, np.__version__, scipy.__version__, _code_digest()):
        h.update(part.encode())
        h.update(b"\0")
    h.update(_model_bytes(setup.model))
    for arr in (setup.t, setup.reference):
        a = np.ascontiguousarray(arr, dtype=np.float64)
        h.update(str(a.shape).encode())
        h.update(a.tobytes())
    return h.hexdigest()


def _read(path: Path, digest: str, shape: tuple[int, int]) -> np.ndarray | None:
    try:
        with np.load(path, allow_pickle=False) as f:
            if str(f["key"]) != digest:
                return None
            cur = np.array(f["current_a"], dtype=np.float64)
    except (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile):
        return None
    return cur if cur.shape == shape and np.all(np.isfinite(cur)) else None


def _write(path: Path, digest: str, current_a: np.ndarray) -> None:
    try:
        path.parent.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=path.parent, prefix=".tmp-", suffix=".npz")
        try:
            with os.fdopen(fd, "wb") as f:
                np.savez(f, key=np.array(digest), current_a=current_a)
            os.replace(tmp, path)
        except BaseException:
            Path(tmp).unlink(missing_ok=True)
            raise
    except OSError:
        pass  # a read-only or full disk only costs the next run the ILC


def _path(folder: Path, digest: str) -> Path:
    return folder / f"ilc-{digest[:32]}.npz"


def cached(setup) -> Path | None:
    """The cache file that holds ``setup``'s current, or None (no cache, or not learnt yet)."""
    folder = cache_dir()
    if folder is None:
        return None
    digest = key(setup)
    path = _path(folder, digest)
    return path if _read(path, digest, (len(setup.t), len(setup.axes))) is not None else None


def learnt_current(setup, *, progress: bool = False) -> tuple[np.ndarray, dict | None]:
    """The ILC's current (n, axes) [A] for ``setup``: read from the cache, or learnt and then stored; and, when
    it was learnt now, the ILC's run (:func:`twin.learn_disturbance.run_ilc`'s dict, whose open-loop replay of
    this current a caller need not run again), None when it was read back."""
    folder = cache_dir()
    shape = (len(setup.t), len(setup.axes))
    if folder is not None:
        digest = key(setup)
        path = _path(folder, digest)
        cur = _read(path, digest, shape)
        if cur is not None:
            return cur, None
    run = learn_disturbance.run_ilc(setup, progress=progress)
    return store(setup, run["result"].current_a), run


def store(setup, current_a: np.ndarray) -> np.ndarray:
    """Keep ``current_a`` (n, axes) [A], the ILC's current for ``setup``, for the next run that learns the same
    (``oht-twin ilc`` stores what it learnt, so a scenario on the same record reads it back); a current of
    another shape or with non-finite samples is not kept. Returns it as float64."""
    cur = np.asarray(current_a, dtype=np.float64)
    folder = cache_dir()
    if folder is not None and cur.shape == (len(setup.t), len(setup.axes)) and np.all(np.isfinite(cur)):
        digest = key(setup)
        _write(_path(folder, digest), digest, cur)
    return cur
