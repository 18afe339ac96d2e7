"""Command-line parsing shared by ``oht-twin`` and its scenarios: refusals in one line, seeds that are seeds, and
durations a study can make."""
from __future__ import annotations

import argparse
import math

from twin.errors import InputError

#: the longest input a study makes of its own [s]: ten minutes at the scenes' 1e-4 s step are six million samples
#: per axis and copy
MAX_STUDY_DURATION_S = 600.0


class Parser(argparse.ArgumentParser):
    """:class:`argparse.ArgumentParser` whose refusals are one line, as every other refusal of the project: the
    program, what was wrong, and where the options are listed (exit 2, before any work)."""

    def error(self, message: str):
        self.exit(2, f"{self.prog}: error: {message} ({self.prog} --help lists the options)\n")


def seed_value(text: str) -> int:
    """An argparse ``type``: a seed is a whole number >= 0 (what numpy's generators take)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} must be a whole number >= 0") from None
    if value < 0:
        raise argparse.ArgumentTypeError(f"{value} must be >= 0")
    return value


def check_duration(value: float, low_s: float, option: str = "--duration") -> None:
    """Refuse (:class:`InputError`, one line) a study's own input length ``value`` [s] outside ``low_s`` to
    :data:`MAX_STUDY_DURATION_S`, or not a number."""
    if not (math.isfinite(value) and low_s <= value <= MAX_STUDY_DURATION_S):
        raise InputError(f"{option} {value:g} s must be from {low_s:g} to {MAX_STUDY_DURATION_S:g} s")
