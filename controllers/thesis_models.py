"""The transfer functions printed in the thesis, as data, keyed by equation number.

Gains are in the thesis' unstated units (its plots use um for displacement and the coil current or a
scaled force as input), so compare shapes after one gain normalization. Free observer gains
(Gain_2, Gain_3) are set to 1.
"""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np


def _poly(*factors) -> np.ndarray:
    out = np.array([1.0])
    for f in factors:
        out = np.polymul(out, np.asarray(f, dtype=float))
    return out


@dataclass(frozen=True)
class ThesisTF:
    """One printed transfer function."""

    eq: str
    num: np.ndarray
    den: np.ndarray
    description: str
    band_hz: tuple[float, float] | None = None

    @property
    def tf(self) -> control.TransferFunction:
        return control.tf(self.num, self.den)

    def response(self, f_hz: np.ndarray) -> np.ndarray:
        """Complex value at s = j 2 pi f."""
        s = 2j * np.pi * np.asarray(f_hz, dtype=float)
        return np.polyval(self.num, s) / np.polyval(self.den, s)


THESIS_TFS: dict[str, ThesisTF] = {
    "3.8": ThesisTF("3.8", 27.76 * _poly([1, 3.23, 661.9]), _poly([1, 2.18, 626.4], [1, 25.55, 4411]),
                    "testbed-hand unit, force F -> hand-unit displacement X1", (0.2, 25.0)),
    "3.12": ThesisTF("3.12", 3.02 * _poly([1, 3.69, 465.1], [1, 1.3, 1289]),
                     _poly([1, 3.2, 438], [1, 2, 1109], [1, 14, 3253]),
                     "single-axis testbed-hand unit-FOUP, F_xx -> X", (0.2, 15.0)),
    "3.13": ThesisTF("3.13", 2.00 * _poly([1, 1.54, 1305], [1, 19.2, 4633]),
                     _poly([1, 3.5, 1219], [1, 11, 5197], [1, 45, 4766]),
                     "multi-axis testbed-hand unit-FOUP, F_x -> X", (0.2, 15.0)),
    "3.14": ThesisTF("3.14", 27.76 * _poly([1, 3.23, 661.9], [1, 0, 0]), _poly([1, 2.18, 626.4], [1, 25.55, 4411]),
                     "testbed-hand unit, current I -> hand-unit acceleration A (3.8 times s^2)", None),
    "4.1": ThesisTF("4.1", _poly([1, 25.55, 4411]), _poly([1, 150], [1, 150]),
                    "disturbance observer of the testbed-hand unit system, X -> I (Gain_2 = 1)", None),
    "4.7": ThesisTF("4.7", _poly([1, 2.3, 1109], [1, 14.4, 3234]), _poly([1, 1.19, 1293], [1, 80], [1, 80]),
                    "disturbance observer of the single-axis FOUP system, X -> F_x (Gain_3 = 1)", None),
    "D.1": ThesisTF("D.1", 0.00725 * _poly([1, 81.36, 4919]), _poly([1, 1127, 0]),
                    "displacement ILC feedback controller C(s)", None),
}
