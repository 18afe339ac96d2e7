"""Lock-in detection of one frequency (thesis eqs 3.3-3.4)."""
from __future__ import annotations

import numpy as np


def lockin(y: np.ndarray, theta: np.ndarray) -> complex:
    """Phasor of ``y`` at the reference phase ``theta`` [rad]: ``y ~ Re(Y) sin(theta) + Im(Y) cos(theta) + c``.

    Over a whole number of periods this is the thesis' lock-in, ``Re(Y) = (2/N) sum y sin(theta)`` and
    ``Im(Y) = (2/N) sum y cos(theta)`` (eqs 3.3-3.4 times two): ``|Y|`` is the amplitude and ``angle(Y)``
    the phase of ``y`` against ``sin(theta)``. Solved as a least-squares fit with an offset ``c``, so a
    window that is not a whole number of samples per period, or an encoder offset, biases nothing.

    Parameters
    ----------
    y : ndarray
        Samples of the measurement over the window.
    theta : ndarray
        Phase of the excitation ``sin(theta)`` at those samples [rad].
    """
    basis = np.column_stack([np.sin(theta), np.cos(theta), np.ones_like(theta)])
    (a, b, _), *_ = np.linalg.lstsq(basis, np.asarray(y, dtype=float), rcond=None)
    return complex(a, b)
