"""The synthetic reference kinds side by side: their spectra and where their hand-unit displacement sits.

For each kind of :data:`sysid.reference.KINDS` and each seed: the acceleration's power spectral density
(Welch), the share of the displacement's power (the Appendix D displacement a testbed plays,
:func:`sysid.conditioning.displacement_from_acceleration`) in the bands of
:func:`sysid.conditioning.displacement_bands_hz`, and the spectrum's crest in
1-60 Hz (its largest 2 Hz band over the median one: a dominant frequency shows as a high crest). Only the
references are looked at: no plant, no controller.
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import numpy as np
from scipy import signal

from sysid.conditioning import band_shares, displacement_bands_hz, displacement_from_acceleration
from sysid.reference import KINDS, oht_reference
from twin.io import pyplot, save_figure, write_results

NAME = "reference_kinds"
#: the band of the crest [Hz] and its resolution [Hz]
CREST_BAND_HZ = (1.0, 60.0)
CREST_WIDTH_HZ = 2.0


@dataclass
class Result:
    """Per kind: the frequencies [Hz] and the median acceleration PSD over seeds [(m/s^2)^2/Hz], and
    ``results`` (results.json: per kind and seed the band shares and the crest, and their medians)."""

    f_hz: np.ndarray
    psd: dict
    results: dict


def crest(f_hz: np.ndarray, psd: np.ndarray) -> float:
    """Largest over median power of the :data:`CREST_WIDTH_HZ` bands in :data:`CREST_BAND_HZ`."""
    edges = np.arange(CREST_BAND_HZ[0], CREST_BAND_HZ[1] + 1e-9, CREST_WIDTH_HZ)
    power = np.array([np.sum(psd[(f_hz >= lo) & (f_hz < hi)]) for lo, hi in zip(edges[:-1], edges[1:])])
    return float(np.max(power) / np.median(power))


def study(seeds: list[int], *, axes: str = "xy", duration_s: float = 4.0, fs_hz: float = 1000.0) -> Result:
    """Every kind on every seed of ``seeds`` (see the module docstring)."""
    res: dict = {"seeds": list(seeds), "axes": axes, "duration_s": duration_s, "fs_hz": fs_hz,
                 "bands_hz": [list(b) for b in displacement_bands_hz(fs_hz)], "kinds": {}}
    psd, f = {}, None
    for kind in KINDS:
        rows, spectra = {}, []
        for seed in seeds:
            _, acc = oht_reference(seed, kind=kind, duration_s=duration_s, fs_hz=fs_hz, axes=axes)
            x = displacement_from_acceleration(acc, 1.0 / fs_hz)
            f, p = signal.welch(acc[:, 0], fs=fs_hz, nperseg=int(fs_hz))
            spectra.append(p)
            rows[str(seed)] = {a: {"displacement_band_shares": band_shares(x[:, i], fs_hz),
                                   "acceleration_crest": crest(*signal.welch(acc[:, i], fs=fs_hz, nperseg=int(fs_hz))),
                                   "displacement_peak_m": float(np.max(np.abs(x[:, i]))),
                                   "acceleration_peak_mps2": float(np.max(np.abs(acc[:, i])))}
                               for i, a in enumerate(axes)}
        psd[kind] = np.median(spectra, axis=0)
        median = {a: {"displacement_band_shares": np.median([r[a]["displacement_band_shares"] for r in rows.values()],
                                                            axis=0).tolist(),
                      "acceleration_crest": float(np.median([r[a]["acceleration_crest"] for r in rows.values()])),
                      "acceleration_crest_max": float(np.max([r[a]["acceleration_crest"] for r in rows.values()]))}
                  for a in axes}
        res["kinds"][kind] = {"per_seed": rows, "median": median}
    return Result(f, psd, {**res, "partial": False})


def save(s: Result, out: Path) -> None:
    """``results.json`` and ``reference_kinds.png`` into ``out``."""
    save_figure(figure(s), out / f"{NAME}.png")
    write_results(out / "results.json", s.results)


def print_summary(s: Result) -> None:
    """Per kind and axis: the median displacement share per band and the acceleration's crest."""
    bands = "  ".join(f"{lo:g}-{hi:g} Hz" for lo, hi in s.results["bands_hz"])
    print(f"{'kind':<12} {'axis':<4}  displacement power share: {bands}   crest (median, max)")
    for kind, e in s.results["kinds"].items():
        for a, m in e["median"].items():
            shares = "  ".join(f"{100 * v:>8.1f}%" for v in m["displacement_band_shares"])
            print(f"{kind:<12} {a:<4}  {shares}   {m['acceleration_crest']:.1f}, {m['acceleration_crest_max']:.1f}")


def figure(s: Result):
    """Median X acceleration PSD per kind (left) and the displacement-power share per band (right)."""
    plt = pyplot()
    fig, (ax0, ax1) = plt.subplots(1, 2, figsize=(12, 4.2))
    kinds = list(s.psd)
    for kind in kinds:
        ax0.loglog(s.f_hz[1:], s.psd[kind][1:], lw=1.2, label=kind)
    ax0.set_xlabel("frequency [Hz]")
    ax0.set_ylabel("X acceleration PSD [(m/s^2)^2/Hz]")
    ax0.set_title("median over seeds", fontsize=9)
    ax0.set_xlim(1.0, 200)
    shown = [p[(s.f_hz >= 1.0) & (s.f_hz <= 200)] for p in s.psd.values()]
    ax0.set_ylim(0.3 * min(p.min() for p in shown), 3 * max(p.max() for p in shown))
    ax0.grid(True, which="both", alpha=0.3)
    ax0.legend(fontsize=8)
    width = 0.8 / len(kinds)
    bands = s.results["bands_hz"]
    labels = [f"{lo:g}-{hi:g}" for lo, hi in bands[:-1]] + [f">{bands[-1][0]:g}"]
    for j, kind in enumerate(kinds):
        per_seed = np.array([r["x"]["displacement_band_shares"] for r in s.results["kinds"][kind]["per_seed"].values()])
        med = np.median(per_seed, axis=0)
        lo, hi = per_seed.min(axis=0), per_seed.max(axis=0)
        x = np.arange(len(bands)) + (j - (len(kinds) - 1) / 2) * width
        ax1.bar(x, 100 * med, width, yerr=[100 * (med - lo), 100 * (hi - med)], capsize=3, label=kind)
    ax1.set_xticks(np.arange(len(bands)), labels)
    ax1.set_xlabel("band [Hz]")
    ax1.set_ylabel("share of the X displacement's power [%]")
    ax1.set_title("median, min-max over seeds", fontsize=9)
    ax1.grid(True, axis="y", alpha=0.3)
    ax1.legend(fontsize=8)
    fig.suptitle(f"reference kinds, seeds {s.results['seeds'][0]}-{s.results['seeds'][-1]}", fontsize=10)
    fig.tight_layout()
    return fig
