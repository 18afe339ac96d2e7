"""The closed loop's small-signal frequency response on the twin: plant, controller and the loop's delay.

The plant is the scene's own linearization at home with the bearing friction off
(:func:`twin.linearize.linearize_frictionless`, MuJoCo's ``mjd_transitionFD``), the controller its linear law
(:func:`controllers.dobc.state_space` for the double PI, the DOBC and the shaped DOBC;
:meth:`controllers.lqg.LQGDesign.controller_ss` for the LQG), joined as :func:`twin.closed_loop.run` joins them:
the controller acts on readings ``delay`` samples old (the testbed's one by default). At each frequency, with
readings ``r``, control currents ``u`` and actuation-VCA currents ``d``:

    r = P_ru u + P_rd d,    u = K(z) z^-delay r    =>    u = (I - L)^-1 K z^-delay P_rd d,    L = K z^-delay P_ru

and any output ``o = P_ou u + P_od d``. Its closed / open ratio is what a small sine on the actuation VCAs shows
at the sine's frequency (the time-domain scan's first-harmonic ratio without encoder counts, friction and the
stroke governor), on a grid as fine as wanted: a transmissibility ratio, which may exceed 1 where the open loop's
path has a zero that the control path lacks. ``S = (I - L)^-1`` is the loop's own sensitivity (at the control
input), the function Bode's integral constrains: for a strictly proper ``L`` (the delay makes it so) and a
stable closed loop, ``(1/pi) int_0^pi ln|det S(e^{j theta})| d theta`` is the sum of ``ln|p|`` over the open
loop's poles outside the unit circle (zero for a stable plant and controller): what the loop takes away in one
band it gives back in another.
"""
from __future__ import annotations

from dataclasses import dataclass

import mujoco
import numpy as np
from scipy.linalg import block_diag

from controllers.constants import LOOP_DELAY_SAMPLES
from controllers.dobc import DoublePI, state_space
from twin.linearize import linearize_frictionless
from twin.names import Indices
from twin.scenes import has_foup

#: outputs reported: name -> the :class:`twin.names.Indices` field of its sensordata rows
SIGNALS = {"hand_unit": "hu", "stroke": "mm", "foup_acc": "foup"}


def controller_state_space(controller, n_axes: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """``controller``'s linear law, all axes, as ``(A, B, C, D)`` from the readings ``[x_hu, x_mm, a_hu]`` per
    axis (grouped by kind: every axis' ``x_hu`` first) [m, m, m/s^2] to the coil currents [A].

    Raises ``TypeError`` for a controller without a linear law of that kind."""
    if isinstance(controller, DoublePI):
        A1, B1, C1, D1 = state_space(controller)
        A, C = block_diag(*[A1] * n_axes), block_diag(*[C1] * n_axes)
        B, D = np.zeros((len(A), 3 * n_axes)), np.zeros((n_axes, 3 * n_axes))
        n1 = len(A1)
        for a in range(n_axes):
            for j in range(2):  # x_hu, x_mm; a double PI reads no accelerometer
                B[a * n1:(a + 1) * n1, j * n_axes + a] = B1[:, j]
                D[a, j * n_axes + a] = D1[0, j]
        return A, B, C, D
    design = getattr(controller, "design", None)
    if design is not None and hasattr(design, "controller_ss"):
        ss = design.controller_ss()
        if ss.ninputs != 3 * n_axes:
            raise TypeError(f"LQG designed for {ss.ninputs // 3} axes, the loop has {n_axes}")
        return (np.asarray(ss.A), np.asarray(ss.B), np.asarray(ss.C), np.asarray(ss.D))
    raise TypeError(f"{type(controller).__name__} has no linear law to analyse: only the shipped classes have one "
                    "(DoublePI, DOBC, ShapedDOBC and LQGController; a controller file may return one of them)")


@dataclass(frozen=True)
class LoopResponse:
    """Open- and closed-loop responses to the actuation-VCA currents, on ``f_hz``.

    ``open`` / ``closed``: signal -> (n_f, n_axes) complex response of the signal's axis ``a`` [signal unit per
    A]: to the current of axis ``a`` alone, or to the ``drive`` of all axes together; ``sensitivity_det``:
    ``det S`` of the loop (n_f,)."""

    f_hz: np.ndarray
    axes: str
    open: dict[str, np.ndarray]
    closed: dict[str, np.ndarray]
    sensitivity_det: np.ndarray

    def ratio(self, signal: str) -> np.ndarray:
        """|closed / open| of ``signal`` per frequency and axis (n_f, n_axes)."""
        return np.abs(self.closed[signal] / self.open[signal])

    def worst_axis(self, signal: str) -> np.ndarray:
        """|closed / open| of ``signal`` per frequency, the larger over the axes (n_f,)."""
        return self.ratio(signal).max(axis=1)

    def loop_sensitivity(self) -> np.ndarray:
        """``|det S| ** (1 / n_axes)`` per frequency (n_f,): the loop's sensitivity magnitude per axis (for one
        axis ``|S|`` itself), the quantity Bode's integral balances."""
        return np.abs(self.sensitivity_det) ** (1.0 / len(self.axes))

    def peak(self, signal: str) -> dict:
        """Of :meth:`worst_axis`: the largest ratio, its frequency [Hz] and axis, and the smallest (the deepest
        reduction every axis gets) with its frequency (:func:`extremes`)."""
        r = self.ratio(signal)
        worst = r.max(axis=1)
        return {**extremes(self.f_hz, worst), "axis": self.axes[int(np.argmax(r[int(np.argmax(worst))]))]}


class LoopModel:
    """A scene's linearized plant with the rows and columns a closed loop uses, built once for many controllers
    and frequencies.

    Parameters
    ----------
    model : mujoco.MjModel
        The scene (friction, if on, is switched off for the linearization).
    axes : str
        The controlled axes, e.g. ``"xy"``.
    delay_samples : int
        Age of the readings the controller acts on [samples] (:class:`twin.sensors.MeasurementModel`'s).
    """

    def __init__(self, model: mujoco.MjModel, axes: str, delay_samples: int = LOOP_DELAY_SAMPLES):
        if int(delay_samples) != delay_samples or delay_samples < 1:
            raise ValueError(f"loop delay {delay_samples!r} must be a whole number of samples >= 1")
        lin = linearize_frictionless(model)
        idx = Indices(model, axes)
        self.axes, self.dt, self.delay = axes, lin.dt, int(delay_samples)
        self.signals = {s: getattr(idx, f) for s, f in SIGNALS.items() if s != "foup_acc" or has_foup(model)}
        #: sensordata rows the controllers read, [x_hu, x_mm, a_hu] each for every axis; the actuators of the
        #: control currents and of the actuation-VCA currents, one per axis
        self.readings = np.concatenate([idx.hu, idx.mm, idx.hu_acc])
        self.controls, self.disturbances = idx.ctrl, idx.dist
        self.A = lin.A
        lam, V = np.linalg.eig(lin.A)
        self._lam, Vi = lam, np.linalg.inv(V)
        self._CV, self._VB, self._D = lin.C @ V, Vi @ lin.B, lin.D
        self._B, self._C = lin.B, lin.C

    def plant(self, f_hz: float) -> np.ndarray:
        """Every sensordata row's response to every actuator at ``f_hz`` (nsensordata, nu), complex."""
        z = np.exp(2j * np.pi * f_hz * self.dt)
        return (self._CV / (z - self._lam)) @ self._VB + self._D

    def response(self, controller, f_hz, drive=None) -> LoopResponse:
        """The loop with ``controller`` on ``f_hz`` [Hz] (:class:`LoopResponse`): each axis driven alone, or, with
        ``drive`` (n_axes,) complex phasors, all axes together (the scan's: Y a quarter period behind X,
        ``[1, -1j]``)."""
        f = np.asarray(f_hz, dtype=float).ravel()
        if f.size == 0 or np.any(f <= 0) or np.any(f >= 0.5 / self.dt):
            raise ValueError(f"frequencies must be in (0, {0.5 / self.dt:g}) Hz")
        n = len(self.axes)
        if drive is not None:
            drive = np.asarray(drive, dtype=complex).ravel()
            if drive.shape != (n,) or not np.all(np.isfinite(drive)) or not np.any(drive):
                raise ValueError(f"drive must be {n} finite phasors, not all zero, got {drive!r}")
        return self._response(controller_state_space(controller, n), f, drive)

    def _response(self, ss, f: np.ndarray, drive) -> LoopResponse:
        """:meth:`response` of a controller's state space ``ss`` (checked frequencies and drive)."""
        Ak, Bk, Ck, Dk = ss
        n = len(self.axes)
        opened = {s: np.zeros((len(f), n), complex) for s in self.signals}
        closed = {s: np.zeros((len(f), n), complex) for s in self.signals}
        det_s = np.zeros(len(f), complex)
        eye_k, eye_u = np.eye(len(Ak)), np.eye(n)
        for i, fi in enumerate(f):
            z = np.exp(2j * np.pi * fi * self.dt)
            p = self.plant(fi)
            K = (Ck @ np.linalg.solve(z * eye_k - Ak, Bk) + Dk) / z ** self.delay  # readings ``delay`` old
            L = K @ p[np.ix_(self.readings, self.controls)]
            T = np.linalg.solve(eye_u - L, K @ p[np.ix_(self.readings, self.disturbances)])  # u per d
            det_s[i] = 1.0 / np.linalg.det(eye_u - L)
            for s, rows in self.signals.items():
                o_d, o_u = p[np.ix_(rows, self.disturbances)], p[np.ix_(rows, self.controls)]
                o_c = o_d + o_u @ T
                opened[s][i], closed[s][i] = ((np.diag(o_d), np.diag(o_c)) if drive is None
                                              else (o_d @ drive, o_c @ drive))
        return LoopResponse(f, self.axes, opened, closed, det_s)

    def closed_loop_poles(self, controller) -> np.ndarray:
        """Eigenvalues of the closed loop's state matrix (plant, controller, the ``delay`` registers of readings)."""
        return self._closed_loop_poles(controller_state_space(controller, len(self.axes)))

    def _closed_loop_poles(self, ss) -> np.ndarray:
        Ak, Bk, Ck, Dk = ss
        A, Bu = self.A, self._B[:, self.controls]
        Cr, Dr = self._C[self.readings], self._D[np.ix_(self.readings, self.controls)]
        nx, nk, nr, d = len(A), len(Ak), len(self.readings), self.delay
        # state [x, xk, r_1 .. r_d]: u = Ck xk + Dk r_d; x+ = A x + Bu u; xk+ = Ak xk + Bk r_d;
        # r_1+ = Cr x + Dr u (this sample's reading), r_(j+1)+ = r_j
        last = slice(nx + nk + (d - 1) * nr, nx + nk + d * nr)
        M = np.zeros((nx + nk + d * nr,) * 2)
        M[:nx, :nx] = A
        M[:nx, nx:nx + nk] = Bu @ Ck
        M[:nx, last] = Bu @ Dk
        M[nx:nx + nk, nx:nx + nk] = Ak
        M[nx:nx + nk, last] = Bk
        first = slice(nx + nk, nx + nk + nr)
        M[first, :nx] = Cr
        M[first, nx:nx + nk] = Dr @ Ck
        M[first, last] += Dr @ Dk
        for j in range(1, d):
            M[nx + nk + j * nr:nx + nk + (j + 1) * nr, nx + nk + (j - 1) * nr:nx + nk + j * nr] = np.eye(nr)
        return np.linalg.eigvals(M)

    def least_damped_mode(self, controller=None) -> dict:
        """The least damped oscillating mode of the plant (``controller`` None) or of the closed loop: its
        frequency [Hz] and damping ratio (poles at z = 1, such as an integrator with no gain, are left out)."""
        poles = self._lam if controller is None else self.closed_loop_poles(controller)
        return least_damped(poles, self.dt)

    def open_loop_unstable_log_sum(self, controller, tol: float = 1e-9) -> float:
        """Sum of ``ln|p|`` over the plant's and the controller's poles outside the unit circle: what Bode's
        integral of ``ln|det S|`` must equal for a stable closed loop."""
        return self._unstable_log_sum(controller_state_space(controller, len(self.axes))[0], tol)

    def _unstable_log_sum(self, Ak: np.ndarray, tol: float = 1e-9) -> float:
        poles = np.concatenate([self._lam, np.linalg.eigvals(Ak) if len(Ak) else np.zeros(0)])
        mag = np.abs(poles)
        return float(np.sum(np.log(mag[mag > 1.0 + tol])))

    def bode_integral(self, controller, n: int = 8000, theta_min: float = 1e-7) -> float:
        """``(1/pi) int_0^pi ln|det S(e^{j theta})| d theta`` by the trapezoid rule on a grid geometric from
        ``theta_min`` [rad per sample] (the integrand's log singularity at 0, where an integrator or a free mass
        makes ``S`` vanish, is integrable: the left-out piece is O(theta_min ln theta_min))."""
        return self._bode_integral(controller_state_space(controller, len(self.axes)), n, theta_min)

    def _bode_integral(self, ss, n: int = 8000, theta_min: float = 1e-7) -> float:
        theta = np.geomspace(theta_min, np.pi * (1 - 1e-12), n)
        r = self._response(ss, theta / (2 * np.pi * self.dt), None)
        return float(np.trapezoid(np.log(np.abs(r.sensitivity_det)), theta) / np.pi)

    def stability(self, controller) -> dict:
        """What the loop with ``controller`` is, beyond its responses, from one state space of its law: Bode's
        integral (:meth:`bode_integral`) beside the open loop's unstable-pole sum it must equal, the largest
        closed-loop pole ``max_abs_pole`` (|z|) and the closed loop's least damped mode."""
        ss = controller_state_space(controller, len(self.axes))
        poles = self._closed_loop_poles(ss)
        return {"bode_integral": self._bode_integral(ss), "unstable_log_sum": self._unstable_log_sum(ss[0]),
                "max_abs_pole": float(np.max(np.abs(poles))), "least_damped_mode": least_damped(poles, self.dt)}


def mode_peak(lm: "LoopModel", controller, mode: dict, signals=("hand_unit", "foup_acc"), half_widths: float = 20.0,
              points: int = 2001, drive=None) -> dict:
    """The loop's ratios at its own least damped mode, which a grid steps over when the loop leaves that mode nearly
    undamped (the hand unit's yaw, zeta ~1e-5: its peak is ~1e-5 Hz wide). ``mode`` is that mode (``f_hz``,
    ``zeta``: :meth:`LoopModel.stability`'s ``least_damped_mode``). On ``points`` frequencies within
    ``half_widths`` half-power bandwidths ``f zeta`` of the mode, each axis driven alone (or all together by
    ``drive``, as :meth:`LoopModel.response` takes it): per signal of
    ``signals`` (those the scene has) and axis the largest closed/open ratio and where (``ratio``, ``at_hz``);
    and the mode itself (``f_hz``, ``zeta``) with ``build_up_s`` = 1 / (zeta 2 pi f), the time a steady drive
    needs to build its response there (the peak is a steady-state one)."""
    f0, zeta = mode["f_hz"], max(mode["zeta"], 1e-12)
    f = f0 + np.linspace(-half_widths, half_widths, points) * f0 * zeta
    f = f[(f > 0) & (f < 0.5 / lm.dt)]
    out = {"f_hz": f0, "zeta": mode["zeta"], "build_up_s": float(1.0 / (zeta * 2.0 * np.pi * max(f0, 1e-12))),
           "signals": {}}
    if f.size == 0:  # a mode at 0 Hz or at Nyquist: no frequency response to read there
        return out
    r = lm.response(controller, f, drive=drive)
    for sig in signals:
        if sig not in r.closed:
            continue
        ratio = r.ratio(sig)
        out["signals"][sig] = {a: {"ratio": float(ratio[:, j].max()), "at_hz": float(f[int(np.argmax(ratio[:, j]))])}
                               for j, a in enumerate(lm.axes)}
    return out


def extremes(f_hz: np.ndarray, values: np.ndarray) -> dict:
    """The largest of ``values`` (one per frequency of ``f_hz`` [Hz]) and where, and the smallest and where:
    ``max_ratio``, ``at_hz``, ``min_ratio``, ``min_at_hz``. Then the largest on each side of the smallest
    (``below_cut_max_ratio`` / ``below_cut_at_hz``, ``above_cut_max_ratio`` / ``above_cut_at_hz``; None where
    the smallest is at that end of the grid): a loop that cuts a band pays for it on both sides, and the side
    below is where a vehicle's speed changes put their motion. "Below the cut" is everything left of the
    smallest value: a hump under the magnet's centring, but also a resonance such as the hand unit's yaw, or the
    cut's own shoulder; where the smallest value is not below 1 there is no cut to speak of."""
    v = np.asarray(values, dtype=float)
    k, m = int(np.argmax(v)), int(np.argmin(v))
    out = {"max_ratio": float(v[k]), "at_hz": float(f_hz[k]), "min_ratio": float(v[m]), "min_at_hz": float(f_hz[m])}
    for side, idx in (("below_cut", np.arange(m)), ("above_cut", np.arange(m + 1, len(v)))):
        j = int(idx[np.argmax(v[idx])]) if idx.size else None
        out[f"{side}_max_ratio"] = None if j is None else float(v[j])
        out[f"{side}_at_hz"] = None if j is None else float(f_hz[j])
    return out


def below_cut_text(v: dict) -> str:
    """``"below the cut 1.20x at 3.0 Hz, "`` from an :func:`extremes` entry, or ``""`` where the
    largest ratio is itself below the cut, nothing lies below it, or nothing is cut (no ratio below 1)."""
    b = v.get("below_cut_max_ratio")
    if b is None or v["below_cut_at_hz"] == v["at_hz"] or v["min_ratio"] >= 1.0:
        return ""
    return f"below the cut {b:.2f}x at {v['below_cut_at_hz']:.1f} Hz, "


def least_damped(poles: np.ndarray, dt: float) -> dict:
    """Of discrete ``poles`` (sample period ``dt`` [s]), the oscillating one with the smallest damping ratio:
    ``{"f_hz", "zeta"}`` of ``s = ln(z) / dt``; poles on the real axis do not oscillate and are left out."""
    z = np.asarray(poles, dtype=complex)
    z = z[(z.imag > 1e-12) & (np.abs(z - 1.0) > 1e-9)]
    if z.size == 0:
        return {"f_hz": float("nan"), "zeta": float("nan")}
    s = np.log(z) / dt
    zeta = -s.real / np.abs(s)
    k = int(np.argmin(zeta))
    return {"f_hz": float(np.abs(s[k]) / (2 * np.pi)), "zeta": float(zeta[k])}
