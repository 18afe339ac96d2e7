"""The lumped mass-spring-damper model of Figure 3-1 as python-control state space (one axis).

Masses: M1 hand unit + actuation-VCA coil, M2 testbed frame (first cantilever mode), M3 FOUP (optional),
m_mm control-VCA moving mass. Springs/dampers: k1,b1 coil to ground (VCA extension springs),
k2,b2 frame to ground, k3,b3 hoist cables hand unit to frame, k4,b4 clamp hand unit to FOUP,
k_mm,b_mm moving-mass bearing. The disturbance force acts on M1; the control force acts on the
moving mass and, reacting, on M1 (an internal force).

Eq 3.11 as printed drops terms; from Figure 3-1 the correct single-input transfer function is
X1/F = B C / (A B C - C (b3 s + k3)^2 - B (b4 s + k4)^2), which this model reproduces (tested).
"""
from __future__ import annotations

from dataclasses import dataclass, fields

import control
import numpy as np


@dataclass(frozen=True)
class LumpedParameters:
    """SI parameters of one axis: masses [kg], stiffness [N/m], damping [N s/m]. ``M3 = 0``: no FOUP."""

    M1: float
    M2: float
    k1: float
    b1: float
    k2: float
    b2: float
    k3: float
    b3: float
    M3: float = 0.0
    k4: float = 0.0
    b4: float = 0.0
    m_mm: float = 1.0
    k_mm: float = 0.0
    b_mm: float = 0.0

    def __post_init__(self) -> None:
        for f in fields(self):
            v = getattr(self, f.name)
            if not np.isfinite(v) or v < 0:
                raise ValueError(f"lumped parameter {f.name} = {v!r} is not physical (must be finite and >= 0)")
        for name in ("M1", "M2", "m_mm"):
            if getattr(self, name) <= 0:
                raise ValueError(f"lumped parameter {name} = {getattr(self, name)!r} is not physical (mass must be > 0)")


def matrices(p: LumpedParameters) -> tuple[np.ndarray, np.ndarray, np.ndarray, list[str]]:
    """Mass, damping and stiffness matrices over absolute coordinates ``[x1, x2, (x3), x_mm]``."""
    names = ["x1", "x2"] + (["x3"] if p.M3 > 0 else []) + ["x_mm"]
    idx = {n: i for i, n in enumerate(names)}
    n = len(names)
    M = np.diag([p.M1, p.M2] + ([p.M3] if p.M3 > 0 else []) + [p.m_mm])
    K = np.zeros((n, n))
    C = np.zeros((n, n))

    def link(mat, a, b, v):
        i = idx[a]
        mat[i, i] += v
        if b is not None:
            j = idx[b]
            mat[j, j] += v
            mat[i, j] -= v
            mat[j, i] -= v

    for mat, vals in ((K, (p.k1, p.k2, p.k3, p.k4, p.k_mm)), (C, (p.b1, p.b2, p.b3, p.b4, p.b_mm))):
        link(mat, "x1", None, vals[0])
        link(mat, "x2", None, vals[1])
        link(mat, "x1", "x2", vals[2])
        if p.M3 > 0:
            link(mat, "x1", "x3", vals[3])
        link(mat, "x1", "x_mm", vals[4])
    return M, C, K, names


def lumped_ss(p: LumpedParameters, dt: float | None = None) -> control.StateSpace:
    """MIMO state space of Figure 3-1: continuous, or sampled with a zero-order hold every ``dt`` [s].

    Inputs (N): ``F_dist`` on the hand unit, ``F_ctrl`` on the moving mass (reaction on the hand unit).
    Outputs: ``x_hu`` [m], ``stroke`` = x_mm - x1 [m], ``acc_hu`` [m/s^2] and, with a FOUP, ``acc_foup`` [m/s^2].
    """
    if dt is not None:
        if not (np.isfinite(dt) and dt > 0):
            raise ValueError(f"sample period {dt!r} s must be finite and > 0")
        return control.sample_system(lumped_ss(p), float(dt), "zoh", name="lumped")
    M, C, K, names = matrices(p)
    n = len(names)
    Minv = np.linalg.inv(M)
    Bf = np.zeros((n, 2))
    Bf[0, 0] = 1.0
    Bf[0, 1] = -1.0
    Bf[-1, 1] = 1.0
    A = np.block([[np.zeros((n, n)), np.eye(n)], [-Minv @ K, -Minv @ C]])
    B = np.vstack([np.zeros((n, 2)), Minv @ Bf])
    acc = np.hstack([-Minv @ K, -Minv @ C])
    rows = [np.eye(2 * n)[0], np.eye(2 * n)[n - 1] - np.eye(2 * n)[0], acc[0]]
    drows = [np.zeros(2), np.zeros(2), (Minv @ Bf)[0]]
    outputs = ["x_hu", "stroke", "acc_hu"]
    if p.M3 > 0:
        rows.append(acc[2])
        drows.append((Minv @ Bf)[2])
        outputs.append("acc_foup")
    return control.ss(A, B, np.array(rows), np.array(drows),
                      inputs=["F_dist", "F_ctrl"], outputs=outputs, name="lumped")


def transfer_function_311(p: LumpedParameters) -> control.TransferFunction:
    """X1/F of eq 3.2 (no FOUP) or the corrected eq 3.11 (with FOUP), moving mass left out."""
    s = control.tf("s")
    A = p.M1 * s**2 + (p.b1 + p.b3 + p.b4) * s + p.k1 + p.k3 + p.k4
    B = p.M2 * s**2 + (p.b2 + p.b3) * s + p.k2 + p.k3
    c3 = p.b3 * s + p.k3
    if p.M3 <= 0:
        return control.minreal(B / (A * B - c3 * c3), verbose=False)
    Cc = p.M3 * s**2 + p.b4 * s + p.k4
    c4 = p.b4 * s + p.k4
    return control.minreal(B * Cc / (A * B * Cc - Cc * c3 * c3 - B * c4 * c4), verbose=False)
