"""Command-line parsing shared by ``oht-twin`` and its scenarios: refusals in one line, and seeds that are seeds."""
from __future__ import annotations

import argparse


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
