"""Is a controller's linear law stable on a plant? Closed-loop poles of a sampled plant and a discrete law.

The plant is continuous (python-control state space with a control-force input and the two displacement
outputs the controllers read), sampled by ZOH at the controller's period; the law is
:func:`controllers.dobc.state_space` (saturation and stroke governor left out: a saturated actuator
keeps an unstable loop bounded, so instability has to be found in the linear loop, before a run).
"""
from __future__ import annotations

from dataclasses import dataclass

import control
import numpy as np

from controllers.dobc import DoublePI, state_space

#: a pole this far outside the unit circle is unstable (an inertial actuator's hand-unit integrator puts
#: one on it: the magnet's mean position is free)
UNSTABLE_MARGIN = 1e-7


@dataclass(frozen=True)
class Stability:
    """Largest closed-loop pole magnitude and where it is."""

    stable: bool
    max_abs_pole: float
    pole_hz: float  # frequency of that pole [Hz]

    def describe(self) -> str:
        # six decimals tell a pole just outside the unit circle; a gain far off puts it at a size said in three digits
        size = f"{self.max_abs_pole:.6f}" if self.max_abs_pole < 1e3 else f"{self.max_abs_pole:.3g}"
        return f"closed-loop pole |z| = {size} at {self.pole_hz:.1f} Hz"


def closed_loop_poles(plant: control.StateSpace, ctl: DoublePI, force_per_amp: float) -> np.ndarray:
    """All discrete poles of the closed loop of ``plant`` and one axis of ``ctl`` (see :func:`closed_loop`)."""
    pd = control.sample_system(plant, ctl.dt, method="zoh")
    Ap, Bp, Cp = pd.A, pd.B[:, :1] * force_per_amp, pd.C[:2]
    Ac, Bc, Cc, Dc = state_space(ctl)
    # the law reads y(k) = Cp x(k) and commands i(k) over the next step (one sample, as on the FPGA)
    top = np.hstack([Ap + Bp @ Dc @ Cp, Bp @ Cc])
    bottom = np.hstack([Bc @ Cp, Ac])
    return np.linalg.eigvals(np.vstack([top, bottom]))


def closed_loop(plant: control.StateSpace, ctl: DoublePI, force_per_amp: float) -> Stability:
    """Closed loop of ``plant`` and one axis of ``ctl``.

    Parameters
    ----------
    plant : control.StateSpace
        Continuous; input 0 is the control force [N] (``force_per_amp`` per coil ampere), outputs 0 and 1
        the hand-unit displacement and the moving-mass stroke [m].
    ctl : DoublePI or DOBC
    force_per_amp : float
        Plant input per coil ampere [N/A].
    """
    poles = closed_loop_poles(plant, ctl, force_per_amp)
    k = int(np.argmax(np.abs(poles)))
    z = poles[k]
    return Stability(bool(np.abs(z) <= 1 + UNSTABLE_MARGIN), float(np.abs(z)),
                     float(abs(np.angle(z)) / (2 * np.pi * ctl.dt)))
