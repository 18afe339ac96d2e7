"""Disturbance observers (thesis section 4.2.2): build from a nominal TF, discretize, export for an FPGA.

``observer_tf`` inverts the minimum-phase part of the nominal plant (disturbance input -> hand-unit
displacement), removes the pole/zero pairs that nearly cancel ("removing similar terms", eqs 4.1 and 4.7),
and adds a low-pass ``Q = (w_q / (s + w_q))^r`` of the relative degree ``r`` so the result is proper
(thesis: (s + 150)^2 for eq 3.8, (s + 80)^2 for eq 3.12). ``discretize`` samples it by Tustin, ZOH or
pole-zero matching and returns difference-equation coefficients (a[0] = 1) and second-order sections
whose poles and zeros are never re-found by rooting a sampled polynomial: at 10 kHz they sit within 1e-2
of z = 1, where rooting a 6th-order polynomial misplaces them by ~1e-3 (measured on the ``foup_x``
observer: the ZOH sections built that way were 20x off the exact ZOH response). Poles are mapped exactly
(``z = e^{sT}`` for ZOH and matched, the bilinear map for Tustin); Tustin and matched map the zeros the
same way; the ZOH zeros, which have no closed form, are the invariant zeros of the ZOH-sampled state space
of a chain of unit-gain sections (generalized eigenvalues, python-control), accurate to ~1e-15.
"""
from __future__ import annotations

import warnings
from dataclasses import dataclass

import control
import numpy as np
from scipy import signal
from scipy.linalg import LinAlgWarning

#: relative natural-frequency distance under which a nominal zero pair and pole pair count as "similar"
CANCEL_TOL = 0.05


def _pairs(roots: np.ndarray) -> list[np.ndarray]:
    """Group roots into conjugate pairs (upper half-plane representative) and real singles."""
    out, used = [], np.zeros(len(roots), dtype=bool)
    for i in np.argsort(-roots.imag):
        if used[i]:
            continue
        used[i] = True
        if roots[i].imag > 1e-9 * max(1.0, abs(roots[i])):
            j = np.argmin(np.where(used, np.inf, np.abs(roots - np.conj(roots[i]))))
            used[j] = True
            out.append(np.array([roots[i], roots[j]]))
        else:
            out.append(np.array([roots[i].real]))
    return out


def observer_tf(nominal: control.TransferFunction, q_rad_s: float, *, cancel_tol: float = CANCEL_TOL,
                gain: float | None = None) -> control.TransferFunction:
    """Continuous disturbance observer ``d_hat / x`` for a nominal ``x / d`` (e.g. eq 3.8 -> eq 4.1).

    Parameters
    ----------
    nominal : control.TransferFunction
        SISO nominal plant, disturbance input -> measured displacement.
    q_rad_s : float
        Corner of the low-pass ``Q`` [rad/s] (150 for eq 4.1, 80 for eq 4.7).
    cancel_tol : float
        A zero pair and a pole pair whose natural frequencies differ by less than this fraction are
        removed together (as the thesis removes ``s^2 + 3.23 s + 661.9`` against ``s^2 + 2.18 s + 626.4``).
    gain : float, optional
        Overall gain (the thesis' free Gain_2 / Gain_3). Default: the exact inverse gain, so that the
        estimate is in the nominal's input units at low frequency.
    """
    if not q_rad_s > 0:
        raise ValueError(f"observer low-pass corner q = {q_rad_s} rad/s must be > 0")
    num = np.atleast_1d(np.squeeze(nominal.num[0][0]))
    den = np.atleast_1d(np.squeeze(nominal.den[0][0]))
    zeros = np.roots(num)
    zeros = zeros[zeros.real < 0]  # the minimum-phase part only
    poles = np.roots(den)
    zp, pp = _pairs(zeros), _pairs(poles)
    wn = lambda grp: float(np.sqrt(np.abs(np.prod(grp))) if len(grp) == 2 else abs(grp[0]))  # noqa: E731
    keep_z, keep_p = list(range(len(zp))), list(range(len(pp)))
    # greedy: the closest similar pairs first
    cand = sorted(((abs(wn(zp[i]) - wn(pp[j])) / wn(pp[j]), i, j) for i in range(len(zp)) for j in range(len(pp))
                   if len(zp[i]) == len(pp[j]) == 2))
    for dist, i, j in cand:
        if dist < cancel_tol and i in keep_z and j in keep_p:
            keep_z.remove(i)
            keep_p.remove(j)
    # inverse: the nominal's poles become zeros, its (kept) zeros poles
    inv_num = np.real(np.poly(np.concatenate([pp[j] for j in keep_p]))) if keep_p else np.array([1.0])
    inv_den = np.real(np.poly(np.concatenate([zp[i] for i in keep_z]))) if keep_z else np.array([1.0])
    r = len(inv_num) - len(inv_den)
    if r > 0:
        inv_den = np.polymul(inv_den, np.poly(np.full(r, -q_rad_s)))
        q_gain = q_rad_s**r
    else:
        q_gain = 1.0
    if gain is None:
        # exact inverse gain: the nominal's DC gain with the removed pairs' DC gains divided out
        k_nom = num[np.nonzero(num)[0][0]] / den[0]
        gain = q_gain / k_nom
    return control.tf(gain * inv_num, inv_den)


def observer_q(observer: control.TransferFunction, q_rad_s: float) -> control.TransferFunction:
    """The low-pass ``Q = (w_q / (s + w_q))^r`` built into ``observer`` (from :func:`observer_tf`): its
    poles at ``-q_rad_s`` counted, unit DC gain. The textbook DOB filters the previous control force by it."""
    poles = np.roots(np.atleast_1d(np.squeeze(observer.den[0][0])))
    r = int(np.sum(np.abs(poles + q_rad_s) < 1e-6 * q_rad_s + 1e-3))
    if r == 0:
        raise ValueError(f"observer has no low-pass pole at -{q_rad_s} rad/s")
    s = control.tf("s")
    return (q_rad_s / (s + q_rad_s)) ** r


@dataclass(frozen=True)
class DiscreteObserver:
    """``b``, ``a`` (highest power first, a[0] = 1), second-order sections, sample period [s], method."""

    b: np.ndarray
    a: np.ndarray
    sos: np.ndarray
    dt: float
    method: str

    def to_json(self) -> dict:
        return {"b": self.b.tolist(), "a": self.a.tolist(), "sos": self.sos.tolist(), "dt": self.dt,
                "method": self.method}

    def tf(self) -> control.TransferFunction:
        """The observer as a discrete ``control.TransferFunction`` (``b / a``, sample period ``dt``)."""
        return control.tf(self.b, self.a, self.dt)


#: discretization methods of :func:`discretize`
METHODS = ("tustin", "zoh", "matched")


def _map_roots(roots: np.ndarray, dt: float, method: str) -> np.ndarray:
    if method in ("zoh", "matched"):
        return np.exp(roots * dt)
    return (1 + roots * dt / 2) / (1 - roots * dt / 2)


def section_chain(tf: control.TransferFunction) -> control.StateSpace:
    """A well-conditioned continuous realization of a proper SISO ``tf``: unit-gain second-order sections
    (from its poles and zeros) in series, the gain on the output.

    The companion realization of a TF whose coefficients span 1 to 1e15 (the ``foup_x`` observer) loses
    the zeros of its sampled form; this chain keeps them to ~1e-15 (tested against the closed-form ZOH zeros
    of first- and second-order systems).
    """
    z, p, k = signal.tf2zpk(np.atleast_1d(np.squeeze(tf.num[0][0])), np.atleast_1d(np.squeeze(tf.den[0][0])))
    sys = None
    for sec in signal.zpk2sos(z, p, 1.0, analog=True):
        part = control.ss(control.tf(sec[:3], sec[3:]))
        sys = part if sys is None else control.series(sys, part)
    return sys * float(k)


def zoh_zeros(tf: control.TransferFunction, dt: float) -> np.ndarray:
    """Zeros of the ZOH-sampled ``tf`` at period ``dt`` [s]: invariant zeros of the sampled
    :func:`section_chain` (``control.zeros``, the QZ algorithm on the Rosenbrock pencil). A strictly proper
    ``tf`` keeps n - 1 of them (the sampling zeros included, e.g. z -> -1 for relative degree 2); the
    pencil's infinite eigenvalues are dropped."""
    sysd = control.sample_system(section_chain(tf), dt, method="zoh")
    n = sysd.nstates
    zeros = np.asarray(control.zeros(sysd), dtype=complex)
    keep = n if abs(float(np.squeeze(sysd.D))) > 0 else n - 1
    return zeros[np.argsort(np.abs(zeros))][:keep]


def discretize(tf: control.TransferFunction, dt: float, method: str = "tustin") -> DiscreteObserver:
    """Sample a proper SISO TF at ``dt`` [s] by Tustin, ZOH or pole-zero matching.

    ``tustin`` and ``zoh`` give the direct form ``b``, ``a`` of ``control.sample_system`` (Matlab's c2d:
    eqs 4.3 and 4.8); ``matched`` maps poles and finite zeros by ``z = e^{sT}`` and each zero at infinity
    to ``z = -1`` (Franklin & Powell; ``control.sample_system(..., "matched")`` drops them instead, which
    delays the output by one sample per missing zero), ``b``, ``a`` its expansion. Every method's gain is
    matched at DC (z = 1, s = 0; Tustin and ZOH keep the DC gain anyway), where an observer of
    :func:`observer_tf` and its Q have a finite non-zero gain. The sections are built from mapped poles
    and zeros (ZOH zeros by :func:`zoh_zeros`), never from roots of ``b``.
    """
    if method not in METHODS:
        raise ValueError(f"discretization method {method!r} must be one of {', '.join(METHODS)}")
    if not (np.isfinite(dt) and dt > 0):
        raise ValueError(f"sample period dt = {dt} s must be > 0")
    num = np.atleast_1d(np.squeeze(tf.num[0][0]))
    den = np.atleast_1d(np.squeeze(tf.den[0][0]))
    if len(num) > len(den):
        raise ValueError("observer is improper (more zeros than poles): add a low-pass")
    p_d = _map_roots(np.roots(den), dt, method)
    if method == "zoh":
        z_d = zoh_zeros(tf, dt)
    else:
        z_d = np.concatenate([_map_roots(np.roots(np.trim_zeros(num, "f")), dt, method),
                              -np.ones(len(den) - len(np.trim_zeros(num, "f")))])
    dc = complex(control.dcgain(tf))
    if method == "matched":
        if not (np.isfinite(dc) and dc != 0):
            raise ValueError("matched discretization needs a finite, non-zero DC gain to match")
        k = float(np.real(dc * np.prod(1 - p_d) / np.prod(1 - z_d)))
        a = np.real(np.poly(p_d))
        b = k * np.real(np.poly(z_d))
        b = np.concatenate([np.zeros(len(a) - len(b)), b])
    else:
        with warnings.catch_warnings():
            # Tustin's solve on the companion form of a 6th-order observer is ill-conditioned (rcond ~1e-16):
            # that limits b, a (the direct form is no better evaluated, see the module doc), not the sections
            warnings.simplefilter("ignore", LinAlgWarning)
            sysd = control.sample_system(tf, dt, method=method)
        b = np.atleast_1d(np.squeeze(sysd.num[0][0])).astype(float)
        a = np.atleast_1d(np.squeeze(sysd.den[0][0])).astype(float)
        b = np.concatenate([np.zeros(len(a) - len(b)), b]) / a[0]
        a = a / a[0]
        # gain: both methods keep the DC gain, so match it there (well conditioned: prod(1 - p) per
        # section); without a finite non-zero DC gain, match the direct form near DC instead
        if np.isfinite(dc) and dc != 0:
            k = float(np.real(dc * np.prod(1 - p_d) / np.prod(1 - z_d)))
        else:
            z0 = np.exp(1e-3j)
            k = float(np.real(np.polyval(b, z0) / np.polyval(a, z0) * np.prod(z0 - p_d) / np.prod(z0 - z_d)))
    return DiscreteObserver(b, a, sections(z_d, p_d, k), float(dt), method)


def sections(z: np.ndarray, p: np.ndarray, k: float) -> np.ndarray:
    """Discrete zeros, poles and gain -> second-order sections (``scipy.signal.zpk2sos``), causal: the
    z = 0 zeros zpk2sos pads a section with (an advance) are shifted back out as delays."""
    sos = signal.zpk2sos(z, p, k)
    extra = len(p) - len(z)
    for sec in sos:
        while extra > 0 and sec[2] == 0.0 and np.any(sec[:2]):
            sec[:3] = [0.0, sec[0], sec[1]]
            extra -= 1
    return sos
