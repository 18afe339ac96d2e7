"""The Bode figure of one disturbance observer and its discretization (``oht-twin observer --out``)."""
from __future__ import annotations

import control
import numpy as np
from scipy import signal

from controllers.observer import DiscreteObserver
from twin.io import pyplot


def observer_bode_figure(observer: control.TransferFunction, disc: DiscreteObserver, title: str, scale: str):
    """One continuous observer and its discretization ``disc`` (:class:`controllers.observer.DiscreteObserver`,
    evaluated on its second-order sections): magnitude [dB, ``scale`` saying of what: "re 1 N/m"] and phase up to
    0.45 of the sample rate (``oht-twin observer --out``)."""
    plt = pyplot()
    f = np.geomspace(0.1, 0.45 / disc.dt, 500)
    w = 2 * np.pi * f
    hc = observer(1j * w)
    _, hd = signal.sosfreqz(np.asarray(disc.sos, dtype=float), worN=w * disc.dt)
    fig, (ax_m, ax_p) = plt.subplots(2, 1, sharex=True, figsize=(8, 5.5))
    for h, label, style in ((hc, "continuous", dict(color="k", lw=2.2, alpha=0.5)),
                            (hd, f"{disc.method} at {1 / disc.dt:g} Hz (SOS)", dict(color="tab:red", ls="--", lw=1))):
        ax_m.semilogx(f, 20 * np.log10(np.abs(h)), label=label, **style)
        ax_p.semilogx(f, np.degrees(np.unwrap(np.angle(h))), **style)
    ax_m.set_ylabel(f"|DO| [dB {scale}]")
    ax_p.set_ylabel("phase [deg]")
    ax_p.set_xlabel("frequency [Hz]")
    ax_m.legend(fontsize=8)
    ax_m.set_title(title, fontsize=10)
    for ax in (ax_m, ax_p):
        ax.grid(True, which="both", alpha=0.3)
    fig.tight_layout()
    return fig
