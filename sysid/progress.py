"""Progress for long work, suited to where it is shown: a tqdm bar on a terminal, a line per stage in a log.

A bar redraws itself with carriage returns, which a log file keeps as one endless line. When stderr is not a
terminal, :func:`progress_bar` gives a :class:`StageLog` instead: one line when the stage starts and one when it
ends (count, unit, wall time and the last status), with the same calls a bar takes (``update``,
``set_postfix``, ``set_postfix_str``, ``close``, iteration, ``with``).
"""
from __future__ import annotations

import sys
import time

from tqdm import tqdm


class StageLog:
    """The log-file form of a progress bar: a start line and an end line on stderr."""

    def __init__(self, iterable=None, total=None, desc: str = "", unit: str = "it", **_ignored):
        self.iterable, self.desc, self.unit = iterable, desc or "working", unit
        self.total = len(iterable) if total is None and hasattr(iterable, "__len__") else total
        self.n, self.status, self._closed = 0, "", False
        self._t0 = time.perf_counter()
        of = "" if self.total is None else f" ({_count(self.total)} {unit})"
        print(f"{self.desc}: started{of}", file=sys.stderr, flush=True)

    def __iter__(self):
        try:
            for item in self.iterable:
                yield item
                self.update()
        finally:
            self.close()

    def __enter__(self):
        return self

    def __exit__(self, *exc):
        self.close()
        return False

    def update(self, n=1) -> None:
        self.n += n

    def set_postfix(self, **kw) -> None:
        self.status = ", ".join(f"{k}={v}" for k, v in kw.items())

    def set_postfix_str(self, s: str, refresh: bool = True) -> None:
        self.status = s

    def close(self) -> None:
        if self._closed:
            return
        self._closed = True
        done = _count(self.n) + ("" if self.total is None else f"/{_count(self.total)}")
        tail = f"; {self.status}" if self.status else ""
        print(f"{self.desc}: {done} {self.unit} in {time.perf_counter() - self._t0:.1f} s{tail}", file=sys.stderr,
              flush=True)


def _count(v) -> str:
    return f"{v:g}" if isinstance(v, float) else str(v)


def progress_bar(iterable=None, *, enabled: bool = True, **kw):
    """A tqdm bar (``kw`` as tqdm takes them) if ``enabled`` and stderr is a terminal; a :class:`StageLog` if
    ``enabled`` and it is not; a silent bar if not ``enabled``."""
    if not enabled:
        return tqdm(iterable, disable=True, **kw)
    if sys.stderr.isatty():
        return tqdm(iterable, **kw)
    return StageLog(iterable, **kw)
