"""Compiled (numba) sample-by-sample kernels of the closed loop: DOBC / double PI / LQG, and the measurement.

The numpy controllers in :mod:`controllers.dobc` are the reference: vectorized over a batch, readable,
85 us per two-axis step. A closed loop on one simulation needs the control law in well under the ~10 us of
an ``mj_step``, so this module holds the same law (same state update, same saturation, anti-windup and
stroke governor; tested equal to the reference) as two small compiled kernels that work in place on the
arrays the simulator exposes:

    before(k, sd, ctrl, state, log, par)   # control law on the delayed readings -> ctrl; disturbance
    after(k, sd, state, log, par) -> code  # read, quantize, log; non-zero code = diverged

and :func:`steps`, which runs both around the physics step for a whole stretch of samples. The LQG
(:class:`controllers.lqg.LQGController`) has its own law, :func:`lqg_law`, and accelerometer reading,
:func:`lqg_read`, around an open loop's :func:`before` / :func:`after` (:func:`lqg_steps`, packed by
:func:`prepare_lqg`); its matrix products are summed in order, so it matches the numpy controller to rounding,
not bit for bit.

The kernels are module-level functions compiled once per process and cached on disk (:mod:`twin.jit`).
Everything that differs between runs is an
argument: :func:`prepare_loop` packs the controller, sensor and indices into one float64 vector ``par``
once per run (few arguments: numba's dispatch costs ~0.2 us per argument and sample), so no per-run
constant is frozen into compiled code and nothing is allocated per step. ``log`` is ``(7, n, n_axes)``:
hand unit [m], stroke [m], control current [A], FOUP acceleration [m/s^2], the hand-unit reading the
controller gets (before the loop delay) [m], the disturbance current [A] (input) and the FOUP clamp slide's
travel from rest [m] (read from ``qpos``; 0 on an axis without a clamp); for a
:class:`controllers.shaped_dobc.ShapedDOBC` an eighth row, the observer's disturbance estimate [N] before the
cancellation filter. No MuJoCo here: indices, arrays and the physics step come from the caller.

The readings are measured as :class:`twin.sensors.MeasurementModel` measures them: the encoder's rounding
to ``quantum_m`` (:func:`twin.sensors.quantize`) and ``delay_samples`` loop samples of delay (a ring of
readings in ``state``); a general hand-unit position sensor (``hu_sos``, ``hu_noise``, ``hu_quantum_m``)
reads ``round(H[x] + noise[k])``: ``H`` the sensor's discrete filter as second-order sections (state in
``state``), ``noise`` precomputed per sample (it is written into ``log[4]`` first and overwritten there by
the reading).
"""
from __future__ import annotations

from typing import NamedTuple

import numpy as np

from controllers.dobc import DOBC, DoublePI
from controllers.lqg import LQGController
from controllers.shaped_dobc import ShapedDOBC
from twin.jit import kernel
from twin.sensors import quantize, quantize_array

#: state layout per axis after the sections: prev_force, int_hu, int_mm, saturated, last_mm, vel_mm, the stroke
#: governor's housing reader (2) and envelope, the authority gain; the ring of delayed readings (hu, mm per axis
#: and slot) comes last in the state
_TAIL = 10

# par (float64, integers stored exactly): [n_axes, kind (0 open loop, 1 double PI, 2 DOBC, 3 shaped DOBC), ns, nq,
# nf, has_foup, has_sensor, has_noise], [kp_hu, ki_hu, kp_mm, ki_mm, kd_mm, dt [s], hu_sign, limit [A],
# hu_force_per_amp [N/A], alpha, quantum [m], hu_quantum [m], runaway [m], delay [samples], governed], the
# governor (:meth:`controllers.stroke.StrokeGovernor.parameters`, 17), the authority gain (1 if on, then
# :meth:`controllers.stroke.AuthorityGain.parameters`, 3), then per axis (n_axes each): the
# sensor-data / actuator indices hu, mm, ctrl, dist, foup, the rest readings hu [m] and foup [m/s^2], the clamp
# slide's qpos address (-1: none) and its rest [m]; last the
# (ns + nq + nf) x 6 second-order sections of the observer, the Q filter and the hand-unit sensor, row after row
_NAX, _KIND, _NS, _NQ, _NF, _FOUP, _SENSOR, _NOISE = range(8)
_GAINS = 8
_DT, _SIGN, _LIMIT, _FPA, _ALPHA, _Q, _HUQ, _RUN, _DELAY, _GOVERNED = range(_GAINS + 5, _GAINS + 15)
_GOV = _GAINS + 15
_G_FLOOR, _G_GAIN, _G_DECAY, _G_CAP, _G_COIL, _G_STROKE, _G_RATE, _G_MASS, _G_GEAR, _G_LIMIT, _G_SHARE, _G_SOS = (
    range(_GOV, _GOV + 12))
_AUTH = _GOV + 17
_A_ON, _A_USAGE, _A_ATTACK, _A_RELEASE = range(_AUTH, _AUTH + 4)
_AXES = _AUTH + 4
_HU, _MM, _CTRL, _DIST, _FOUP_IDX, _REST_HU, _REST_FOUP, _CLAMP, _REST_CLAMP = range(9)  # blocks of n_axes
_BLOCKS = 9  # after _AXES
#: rows of ``log``: the clamp travel, and a shaped DOBC's disturbance estimate after it
LOG_CLAMP, LOG_ESTIMATE = 6, 7


@kernel
def _ring(par, k, a):  # pragma: no cover - compiled
    """Offset in the state of the (hu, mm) readings axis ``a`` acts on at sample ``k`` (written at ``k - delay``)."""
    n_ax, ns, nq, nf = int(par[_NAX]), int(par[_NS]), int(par[_NQ]), int(par[_NF])
    n_l = int(par[_AXES + _BLOCKS * n_ax + 6 * (ns + nq + nf)]) if int(par[_KIND]) == 3 else 0
    base = n_ax * (2 * ns + 2 * nq + _TAIL) + n_ax * 2 * nf + (n_ax + 1) * n_l
    return base + 2 * ((k % int(par[_DELAY])) * n_ax + a)


@kernel
def _sections(par, p0, n, st, z0, v):  # pragma: no cover - compiled
    """``v`` through ``n`` second-order sections stored from ``par[p0]`` (b0 b1 b2 a0 a1 a2 a section;
    transposed direct form II as scipy.signal.sosfilt; state ``st[z0:z0 + 2 n]``, updated); the output."""
    for s in range(n):
        r, z = p0 + 6 * s, z0 + 2 * s
        y = par[r] * v + st[z]
        st[z] = par[r + 1] * v - par[r + 4] * y + st[z + 1]
        st[z + 1] = par[r + 2] * v - par[r + 5] * y
        v = y
    return v


@kernel
def _governed_side(par, x, v, a):  # pragma: no cover - compiled
    """The largest current [A] towards the stop at ``+S`` (:meth:`controllers.stroke.StrokeGovernor._side`,
    operation for operation) for a magnet at ``x`` [m] moving at ``v`` [m/s], housing bound ``a`` [m/s^2]."""
    a_b = par[_G_SHARE] * (par[_G_COIL] - a)
    room = max(par[_G_STROKE] - x, 0.0)
    w_max = np.sqrt(2.0 * a_b * room)
    outward = max(v, 0.0)
    if outward < w_max:
        follow = a_b * outward / max(w_max, 1e-12)
    else:
        follow = np.inf if outward > 0.0 else 0.0
    dw_max = par[_G_RATE] * (w_max - v) - follow
    return max(par[_G_MASS] * (dw_max - a) / par[_G_GEAR], -par[_G_LIMIT])


@kernel
def _velocity(st, t, xm, alpha, dt):  # pragma: no cover - compiled
    """The magnet's encoder velocity ``st[t + 5]`` [m/s] (a difference through a one-pole low-pass ``alpha``)
    advanced by the reading ``xm`` [m], which becomes the last reading ``st[t + 4]``."""
    st[t + 5] = alpha * st[t + 5] + (1.0 - alpha) * (xm - st[t + 4]) / dt
    st[t + 4] = xm


@kernel
def _authority(par, st, t, xm):  # pragma: no cover - compiled
    """The authority gain ``st[t + 9]`` advanced by one sample (:class:`controllers.stroke.AuthorityGain`, on
    the housing bound the governor read last sample) for a magnet at ``xm`` [m] moving at ``st[t + 5]``."""
    bound = min(par[_G_FLOOR] + par[_G_GAIN] * st[t + 8], par[_G_CAP])
    a_b = par[_G_SHARE] * (par[_G_COIL] - bound)
    v = st[t + 5]
    stop = v * v / (2.0 * a_b) if v * xm > 0.0 else 0.0
    over = (abs(xm) + stop) / par[_G_STROKE] - par[_A_USAGE]
    if over > 0.0:
        st[t + 9] = max(0.0, st[t + 9] - over * par[_A_ATTACK])
    else:
        st[t + 9] = min(1.0, st[t + 9] + par[_A_RELEASE])
    return st[t + 9]


@kernel
def _govern(par, st, t, x, xm, c):  # pragma: no cover - compiled
    """The stroke governor (:class:`controllers.stroke.StrokeGovernor`): read the housing off the hand-unit
    reading ``x`` [m], then clip the command ``c`` [A] into the band that can still brake a magnet at ``xm``
    (an empty band: the bound of the stop the magnet would reach first, as ``StrokeGovernor.clip``)."""
    acc = _sections(par, _G_SOS, 1, st, t + 6, x)
    env = max(abs(acc), st[t + 8] * par[_G_DECAY])
    st[t + 8] = env
    bound = min(par[_G_FLOOR] + par[_G_GAIN] * env, par[_G_CAP])
    v = st[t + 5]
    low = max(-_governed_side(par, -xm, -v, bound), -par[_G_LIMIT])
    high = min(_governed_side(par, xm, v, bound), par[_G_LIMIT])
    if low > high:  # an empty band: the stop the magnet would reach first, braked along the curve, wins
        a_b = par[_G_SHARE] * (par[_G_COIL] - bound)
        return high if xm + v * abs(v) / (2.0 * a_b) >= 0.0 else low
    return min(max(c, low), high)


@kernel
def _saturate(c, limit):  # pragma: no cover - compiled
    """``c`` clipped to +-``limit``."""
    if c > limit:
        return limit
    if c < -limit:
        return -limit
    return c


@kernel
def before(k, sd, ctrl, st, log, par):  # pragma: no cover - compiled
    """Sample ``k``: disturbance and control current into ``ctrl`` from the readings of sample ``k - delay``."""
    n_ax, kind, ns, nq = int(par[_NAX]), int(par[_KIND]), int(par[_NS]), int(par[_NQ])
    per_axis = 2 * ns + 2 * nq + _TAIL
    sec = _AXES + _BLOCKS * n_ax  # the observer's sections, then Q's
    dt, hu_sign, limit, hu_fpa = par[_DT], par[_SIGN], par[_LIMIT], par[_FPA]
    # shaped DOBC: after all sections, n_l, theta (n_ax x (1 + n_l)), A (n_l x n_l), b (n_l); its states after
    # the sensor filters' (n_ax x n_l, then n_l of scratch)
    shp = sec + 6 * (ns + nq + int(par[_NF]))
    n_l = int(par[shp]) if kind == 3 else 0
    lag0 = n_ax * per_axis + n_ax * 2 * int(par[_NF])
    alpha, governed = par[_ALPHA], par[_GOVERNED] != 0.0
    g = _GAINS
    for a in range(n_ax):
        ctrl[int(par[_AXES + _DIST * n_ax + a])] = log[5, k, a]
        if kind == 0:
            continue
        b = a * per_axis
        t = b + 2 * ns + 2 * nq
        r = _ring(par, k, a)
        x = st[r]
        xm = st[r + 1]
        c = 0.0
        if kind >= 2:  # observer on the hand unit minus the Q-filtered previous force
            v = _sections(par, sec, ns, st, b, x)
            w = _sections(par, sec + 6 * ns, nq, st, b + 2 * ns, st[t])
            d = v - w
            if kind == 3:  # the cancellation filter W(z) on the estimate, then its Laguerre states
                th = shp + 1 + a * (1 + n_l)
                am = shp + 1 + n_ax * (1 + n_l)
                bm = am + n_l * n_l
                lag, scratch = lag0 + a * n_l, lag0 + n_ax * n_l
                ff = par[th] * d
                for j in range(n_l):
                    ff += par[th + 1 + j] * st[lag + j]
                for i in range(n_l):
                    acc = par[bm + i] * d
                    for j in range(n_l):
                        acc += par[am + i * n_l + j] * st[lag + j]
                    st[scratch + i] = acc
                for i in range(n_l):
                    st[lag + i] = st[scratch + i]
                log[LOG_ESTIMATE, k, a] = d
                d = ff
            c = -d / hu_fpa
        # double PI, integrators frozen while the last output was governed or saturated
        if st[t + 3] == 0.0:
            st[t + 1] += -x * dt
            st[t + 2] += -xm * dt
        _velocity(st, t, xm, alpha, dt)
        c += hu_sign * (par[g] * -x + par[g + 1] * st[t + 1])  # the suppression
        centre = par[g + 2] * -xm + par[g + 3] * st[t + 2] - par[g + 4] * st[t + 5]
        if par[_A_ON] != 0.0:  # the authority gain, on the housing bound the governor read last sample
            c = _authority(par, st, t, xm) * c + centre
        else:
            c = c + centre
        law = c
        if governed:
            c = _govern(par, st, t, x, xm, c)
        sat = _saturate(c, limit)
        st[t + 3] = 1.0 if sat != law else 0.0
        st[t] = sat * hu_fpa
        ctrl[int(par[_AXES + _CTRL * n_ax + a])] = sat
        log[2, k, a] = sat


@kernel
def after(k, sd, qp, st, log, par):  # pragma: no cover - compiled
    """Sample ``k`` after ``mj_step`` (``sd`` the sensor data, ``qp`` the joint positions): log, the readings into
    their ring slot (read at sample ``k + delay``); returns 1 + axis of a runaway, else 0."""
    n_ax, ns, nq, nf = int(par[_NAX]), int(par[_NS]), int(par[_NQ]), int(par[_NF])
    has_foup, has_sensor, has_noise = par[_FOUP] != 0.0, par[_SENSOR] != 0.0, par[_NOISE] != 0.0
    per_axis = 2 * ns + 2 * nq + _TAIL
    fbase = n_ax * per_axis
    hsec = _AXES + _BLOCKS * n_ax + 6 * (ns + nq)  # the sensor filter's sections
    quantum, hu_quantum, runaway_m = par[_Q], par[_HUQ], par[_RUN]
    ax = _AXES
    code = 0
    for a in range(n_ax):
        r = _ring(par, k, a)
        x = sd[int(par[ax + _HU * n_ax + a])] - par[ax + _REST_HU * n_ax + a]
        xm = sd[int(par[ax + _MM * n_ax + a])]
        log[0, k, a] = x
        log[1, k, a] = xm
        if has_foup:
            log[3, k, a] = sd[int(par[ax + _FOUP_IDX * n_ax + a])] - par[ax + _REST_FOUP * n_ax + a]
        clamp = int(par[ax + _CLAMP * n_ax + a])
        if clamp >= 0:
            log[LOG_CLAMP, k, a] = qp[clamp] - par[ax + _REST_CLAMP * n_ax + a]
        if has_sensor:
            y = _sections(par, hsec, nf, st, fbase + a * 2 * nf, x)
            if has_noise:
                y += log[4, k, a]
            st[r] = quantize(y, hu_quantum)
        else:
            st[r] = quantize(x, quantum)
        st[r + 1] = quantize(xm, quantum)
        log[4, k, a] = st[r]
        if not np.isfinite(x) or abs(x) >= runaway_m:
            code = a + 1
    return code


@kernel
def steps(k0, k1, step, mp, dp, sd, qp, ctrl, st, log, par, warn):  # pragma: no cover - compiled
    """Samples ``k0 .. k1 - 1`` of the loop with no Python between them: :func:`before`, the physics step
    ``step(mp, dp)`` (MuJoCo's ``mj_step`` on the raw model and data, :data:`twin.native_step.MJ_STEP`), then
    :func:`after`. ``warn`` is the data's warning counters (``MjData.warning.number``), looked at after every
    sample as the Python loop does (MuJoCo resets the data at some warnings: the run stops at that sample).
    Returns the first sample that diverged (a runaway or a warning), else ``k1``."""
    for k in range(k0, k1):
        before(k, sd, ctrl, st, log, par)
        step(mp, dp)
        if after(k, sd, qp, st, log, par) != 0:
            return k
        for w in range(warn.shape[0]):
            if warn[w] != 0:
                return k
    return k1


# the LQG's own vector ``lq``: [n_x, nf, kp, kd, magnet rest (n_ax), accelerometer sensor-data indices (n_ax) and
# readings at rest (n_ax), F (n_x x n_x), G (n_x x n_ax), L (n_x x 3 n_ax), K (n_ax x n_x), Af (nf x nf), bf, cf
# (nf each), df, FOUP rows (n_ax x n_x), FOUP feed-through (n_ax x n_ax)]; its state ``xs``: [xh, the next xh
# (n_x each), the accelerometer filters (n_ax x nf), a filter's scratch (nf), y (3 n_ax), the last currents
# (n_ax), the ring of accelerometer readings (delay x n_ax)]
_LQ_NX, _LQ_NF, _LQ_KP, _LQ_KD, _LQ_AXES = range(5)


@kernel
def lqg_layout(nx, nf, n_ax):  # pragma: no cover - compiled
    """Offsets in the LQG's state ``xs`` of xh, the next xh, the accelerometer filters, the filter's scratch, y,
    the last currents and the accelerometer ring (its slots follow, ``n_ax`` each)."""
    xf = 2 * nx
    scratch = xf + n_ax * nf
    y = scratch + nf
    up = y + 3 * n_ax
    return 0, nx, xf, scratch, y, up, up + n_ax


@kernel
def _dot(v, v0, m, m0, n):  # pragma: no cover - compiled
    """``sum_j v[v0 + j] * m[m0 + j]`` over ``j < n``, summed in order."""
    acc = 0.0
    for j in range(n):
        acc += v[v0 + j] * m[m0 + j]
    return acc


@kernel
def lqg_law(k, ctrl, st, log, par, lq, xs, est):  # pragma: no cover - compiled
    """Sample ``k`` of :class:`controllers.lqg.LQGController` (its operations, each matrix product summed in order) on the
    readings of sample ``k - delay``: the coil currents into ``ctrl`` and ``log[2]``; the FOUP estimate into
    ``est[k]`` while ``k < len(est)``. ``par`` is an open loop's (:func:`prepare_loop`) with the LQG's limits,
    stroke governor and authority gain: its ring holds the encoders' readings, ``xs`` the accelerometer's."""
    n_ax, delay = int(par[_NAX]), int(par[_DELAY])
    nx, nf = int(lq[_LQ_NX]), int(lq[_LQ_NF])
    rest, f0 = _LQ_AXES, _LQ_AXES + 3 * n_ax
    g0 = f0 + nx * nx
    l0 = g0 + nx * n_ax
    k0 = l0 + nx * 3 * n_ax
    af0 = k0 + n_ax * nx
    bf0 = af0 + nf * nf
    cf0 = bf0 + nf
    df = lq[cf0 + nf]
    fr0 = cf0 + nf + 1
    fd0 = fr0 + n_ax * nx
    xh, nxt, xf, scratch, y, up, ring0 = lqg_layout(nx, nf, n_ax)
    ring = ring0 + (k % delay) * n_ax
    for a in range(n_ax):
        r = _ring(par, k, a)
        acc = xs[ring + a]
        xs[y + a] = st[r]
        xs[y + n_ax + a] = st[r + 1] - lq[rest + a]
        xs[y + 2 * n_ax + a] = _dot(xs, xf + a * nf, lq, cf0, nf) + df * acc
        for i in range(nf):
            xs[scratch + i] = _dot(xs, xf + a * nf, lq, af0 + i * nf, nf) + acc * lq[bf0 + i]
        for i in range(nf):
            xs[xf + a * nf + i] = xs[scratch + i]
    for i in range(nx):  # predict this sample's state from last sample's readings and applied currents
        v = _dot(xs, xh, lq, f0 + i * nx, nx)
        v += _dot(xs, up, lq, g0 + i * n_ax, n_ax)
        v += _dot(xs, y, lq, l0 + i * 3 * n_ax, 3 * n_ax)
        xs[nxt + i] = v
    for i in range(nx):
        xs[xh + i] = xs[nxt + i]
    for a in range(n_ax):
        ctrl_a = -_dot(xs, xh, lq, k0 + a * nx, nx)
        log[2, k, a] = ctrl_a  # the law's command until the current replaces it below
    if k < est.shape[0]:
        for a in range(n_ax):
            w = 0.0
            for b in range(n_ax):
                w += log[2, k, b] * lq[fd0 + a * n_ax + b]
            est[k, a] = _dot(xs, xh, lq, fr0 + a * nx, nx) + w
    kp, kd = lq[_LQ_KP], lq[_LQ_KD]
    for a in range(n_ax):
        r = _ring(par, k, a)
        x, xm = st[r], st[r + 1]
        t = a * _TAIL
        _velocity(st, t, xm, par[_ALPHA], par[_DT])
        c = log[2, k, a]
        if par[_A_ON] != 0.0:  # backed off about the magnet's centring while it runs out of stroke
            centre = -(kp * xm + kd * st[t + 5])
            c = _authority(par, st, t, xm) * (c - centre) + centre
        cur = _saturate(_govern(par, st, t, x, xm, c), par[_LIMIT])
        xs[up + a] = cur
        ctrl[int(par[_AXES + _CTRL * n_ax + a])] = cur
        log[2, k, a] = cur


@kernel
def lqg_read(k, sd, par, lq, xs, noise):  # pragma: no cover - compiled
    """After ``mj_step`` of sample ``k``: the hand-unit accelerometers (minus their rest reading, plus the
    sample's noise) into their ring slot, read at sample ``k + delay``."""
    n_ax, delay = int(par[_NAX]), int(par[_DELAY])
    nx, nf = int(lq[_LQ_NX]), int(lq[_LQ_NF])
    ring = lqg_layout(nx, nf, n_ax)[6] + (k % delay) * n_ax
    for a in range(n_ax):
        xs[ring + a] = sd[int(lq[_LQ_AXES + n_ax + a])] - lq[_LQ_AXES + 2 * n_ax + a] + noise[k, a]


@kernel
def lqg_steps(k0, k1, step, mp, dp, sd, qp, ctrl, st, log, par, warn, lq, xs, noise, est):  # pragma: no cover
    """:func:`steps` for the LQG: samples ``k0 .. k1 - 1`` of :func:`before` (the disturbance), :func:`lqg_law`,
    the physics step, :func:`after` and :func:`lqg_read`. Returns the first sample that diverged, else ``k1``."""
    for k in range(k0, k1):
        before(k, sd, ctrl, st, log, par)
        lqg_law(k, ctrl, st, log, par, lq, xs, est)
        step(mp, dp)
        if after(k, sd, qp, st, log, par) != 0:
            return k
        lqg_read(k, sd, par, lq, xs, noise)
        for w in range(warn.shape[0]):
            if warn[w] != 0:
                return k
    return k1


class Loop(NamedTuple):
    """One run's arrays for :func:`before` / :func:`after` (made by :func:`prepare_loop`)."""

    state: np.ndarray  # controller and sensor-filter state, updated in place
    log: np.ndarray  # (7 or 8, n, n_axes): filled in place; log[5] the disturbance current [A]
    par: np.ndarray  # float64: sizes, flags, gains, limits, quanta, indices, rest readings, sections


def prepare_loop(ctl: DoublePI | None, *, hu_idx, mm_idx, ctrl_idx, dist_idx, foup_idx, disturbance: np.ndarray,
                 rest_hu: np.ndarray, rest_foup: np.ndarray | None, quantum_m: float, runaway_m: float,
                 delay_samples: int = 1, hu_quantum_m: float | None = None, hu_sos: np.ndarray | None = None,
                 hu_noise: np.ndarray | None = None, rest_mm: np.ndarray | None = None,
                 clamp_adr=None, rest_clamp: np.ndarray | None = None) -> Loop:
    """Pack one run of ``ctl`` (a :class:`ShapedDOBC`, a :class:`DOBC`, a :class:`DoublePI` or None = open loop)
    for the kernels.

    ``disturbance`` ``(n, n_axes)`` [A]. ``quantum_m`` [m] rounds both readings unless a hand-unit sensor is
    given: ``hu_quantum_m`` [m] (its rounding), ``hu_sos`` ``(nf, 6)`` (its filter), ``hu_noise``
    ``(n, n_axes)`` [m] (its noise per sample); then ``quantum_m`` rounds the stroke only. The controller acts
    on readings ``delay_samples`` (>= 1) samples old; until the first arrives it reads the plant at rest: the
    hand unit at 0 and the magnets at their encoders' readings ``rest_mm`` [m] (default 0), which is also where
    its velocity estimate starts. ``clamp_adr`` (per axis, -1: none) are the FOUP clamp slides' ``qpos``
    addresses and ``rest_clamp`` [m] their rest, which ``log[6]`` is relative to (default: no clamp). A run is
    then ``before(k, sd, ctrl, L.state, L.log, L.par)``, ``mj_step``, ``after(k, sd, qpos, L.state, L.log,
    L.par)`` for each sample ``k``.
    """
    idx = [np.asarray(i, np.int64).ravel() for i in (hu_idx, mm_idx, ctrl_idx, dist_idx)]
    n_ax = len(idx[0])
    has_foup = foup_idx is not None
    idx.append(np.asarray(foup_idx if has_foup else np.zeros(n_ax), np.int64).ravel())
    rest_hu = np.asarray(rest_hu, float).ravel()
    rest_foup = np.asarray(rest_foup if has_foup else np.zeros(n_ax), float).ravel()
    idx.append(np.asarray(-np.ones(n_ax) if clamp_adr is None else clamp_adr, np.int64).ravel())
    rest_clamp = np.asarray(np.zeros(n_ax) if rest_clamp is None else rest_clamp, float).ravel()
    dist = np.asarray(disturbance, dtype=float).reshape(len(disturbance), n_ax)
    shaped = isinstance(ctl, ShapedDOBC)
    log = np.zeros((8 if shaped else 7, len(dist), n_ax))
    log[5] = dist
    has_sensor = hu_quantum_m is not None or hu_sos is not None or hu_noise is not None
    hsos = np.zeros((0, 6)) if hu_sos is None else np.asarray(hu_sos, dtype=float).reshape(-1, 6)
    has_noise = hu_noise is not None
    if has_noise:
        log[4] = np.asarray(hu_noise, dtype=float).reshape(len(dist), n_ax)
    hu_quantum = float(quantum_m if hu_quantum_m is None else hu_quantum_m)
    kind = 0 if ctl is None else (3 if shaped else 2 if isinstance(ctl, DOBC) else 1)
    sos = qsos = np.zeros((0, 6))
    governor = np.zeros(_AUTH - _GOV)
    authority = np.zeros(_AXES - _AUTH)
    if ctl is None:
        gains = np.zeros(5)
        dt = hu_sign = limit = hu_fpa = alpha = 1.0
        governed = 0.0
    else:
        g = ctl.gains
        gains = np.array([g.kp_hu, g.ki_hu, g.kp_mm, g.ki_mm, g.kd_mm], dtype=float)
        dt, hu_sign, limit, alpha, hu_fpa = ctl.dt, ctl.hu_sign, ctl.limit, ctl.alpha, ctl.hu_force_per_amp
        governed = float(ctl.governor is not None)
        if ctl.governor is not None:
            governor = ctl.governor.parameters()
        if ctl.authority is not None:
            authority = np.concatenate([[1.0], ctl.authority.parameters()])
        if kind >= 2:
            sos = np.asarray(ctl.observer.sos, dtype=float).reshape(-1, 6)
            qsos = np.asarray(ctl.q.sos, dtype=float).reshape(-1, 6) if ctl.q is not None else qsos
    ns, nq, nf = len(sos), len(qsos), len(hsos)
    head = [n_ax, kind, ns, nq, nf, has_foup, has_sensor, has_noise]
    if int(delay_samples) != delay_samples or delay_samples < 1:
        raise ValueError(f"loop delay {delay_samples!r} must be a whole number of samples >= 1 (a reading is taken "
                         "after the step it starts)")
    scalars = [dt, hu_sign, limit, hu_fpa, alpha, quantum_m, hu_quantum, runaway_m, delay_samples, governed]
    shaping = []
    n_l = 0
    if shaped:
        A, b = ctl.shaping.network()
        n_l = len(b)
        shaping = [np.array([n_l], dtype=float), ctl.shaping.theta[:n_ax].ravel(), A.ravel(), b]
    par = np.concatenate([np.array(head, dtype=float), gains, np.array(scalars, dtype=float), governor, authority,
                          *idx[:5], rest_hu, rest_foup, idx[5], rest_clamp, sos.ravel(), qsos.ravel(),
                          hsos.ravel(), *shaping])
    assert len(par) == (_AXES + _BLOCKS * n_ax + 6 * (ns + nq + nf)
                        + (1 + n_ax * (1 + n_l) + n_l * n_l + n_l if shaped else 0))
    # the sensor filters' state after the axes', then a shaped DOBC's Laguerre states and scratch, then the
    # ring of delayed readings (the plant at rest: the hand unit at 0, the magnets at ``rest_mm``, set below)
    state = np.zeros(n_ax * (2 * ns + 2 * nq + _TAIL) + n_ax * 2 * nf + (n_ax + 1) * n_l
                     + 2 * n_ax * int(delay_samples))
    tails = np.arange(n_ax) * (2 * ns + 2 * nq + _TAIL) + 2 * ns + 2 * nq
    state[tails + 9] = 1.0  # the authority gain starts at 1
    if rest_mm is not None:  # the readings in flight at the start, and the velocity filter's last reading
        mm0 = quantize_array(np.asarray(rest_mm, float).ravel(), float(quantum_m))  # as the Python loop rounds
        ring = len(state) - 2 * n_ax * int(delay_samples)
        for slot in range(int(delay_samples)):
            state[ring + 2 * (slot * n_ax + np.arange(n_ax)) + 1] = mm0
        state[tails + 4] = mm0
    return Loop(state, log, par)


def _write_back_tails(st: np.ndarray, tails: np.ndarray, ctl) -> None:
    """What every controller's per-axis tail of the state holds, from ``st`` at the offsets ``tails`` (one per
    axis) into ``ctl`` (batch 1): the encoder velocity filter (last reading, velocity), the stroke governor's
    housing reader, envelope and bound, the authority gain."""
    ctl.last_mm[0], ctl.vel_mm[0] = st[tails + 4], st[tails + 5]
    g = ctl.governor
    if g is not None:
        g.reader.z[0, 0] = st[tails[:, None] + [6, 7]]
        g.envelope[0] = st[tails + 8]
        g.housing_bound(g.envelope[0], out=g.housing_acc[0])
    if ctl.authority is not None:
        ctl.authority.kappa[0] = st[tails + 9]


def write_back_loop(L: Loop, ctl: DoublePI | None, samples: int) -> None:
    """Leave ``ctl`` as its own steps would have after a run of the compiled loop.

    Parameters
    ----------
    L : Loop
        The run's arrays (:func:`prepare_loop`), after :func:`before` / :func:`after` ran ``samples`` samples.
    ctl : DoublePI, DOBC or ShapedDOBC, or None
        The controller the loop was prepared from (batch 1); None (open loop): nothing to do.
    samples : int
        Samples run.

    What is written: the integrators, the saturation flags, the encoder velocity filter, the stroke governor's
    housing reader and envelope, the authority gain; a DOBC's observer, Q filter and last control force; a shaped
    DOBC's Laguerre states and sample count.
    """
    if ctl is None or samples < 1:
        return
    n_ax, ns, nq = int(L.par[_NAX]), int(L.par[_NS]), int(L.par[_NQ])
    per_axis = 2 * ns + 2 * nq + _TAIL
    st = L.state
    tails = np.arange(n_ax) * per_axis + 2 * ns + 2 * nq
    ctl.int_hu[0], ctl.int_mm[0] = st[tails + 1], st[tails + 2]
    ctl.saturated[0] = st[tails + 3] != 0.0
    _write_back_tails(st, tails, ctl)
    if isinstance(ctl, DOBC):
        for a, t in enumerate(tails):
            b = a * per_axis
            ctl.observer.z[:, 0, a] = st[b:b + 2 * ns].reshape(ns, 2)
            if ctl.q is not None:
                ctl.q.z[:, 0, a] = st[b + 2 * ns:t].reshape(nq, 2)
        ctl.prev_force[0] = st[tails]
    if isinstance(ctl, ShapedDOBC):
        n_l = ctl.lag.shape[2]
        lag0 = n_ax * per_axis + n_ax * 2 * int(L.par[_NF])
        ctl.lag[0] = st[lag0:lag0 + n_ax * n_l].reshape(n_ax, n_l)
        ctl._k = int(samples)
    ctl._fresh = False


class LQGLoop(NamedTuple):
    """One LQG run's arrays for :func:`lqg_steps` (made by :func:`prepare_lqg`)."""

    state: np.ndarray  # the encoders' ring, velocity filters, governor and authority gain (as :class:`Loop`)
    log: np.ndarray  # (7, n, n_axes), as :class:`Loop`
    par: np.ndarray  # an open loop's with the LQG's limits, governor and authority gain
    lq: np.ndarray  # the LQG's matrices, rest readings and accelerometer indices
    xs: np.ndarray  # the LQG's state and the accelerometer's ring
    noise: np.ndarray  # (n, n_axes) accelerometer noise per sample [m/s^2]
    est: np.ndarray  # (n_record, n_axes) the FOUP estimate per sample [m/s^2] (n_record 0: none kept)


def prepare_lqg(ctl: LQGController, *, acc_idx, acc_rest: np.ndarray, acc_noise: np.ndarray, n_record: int = 0,
                **loop) -> LQGLoop:
    """Pack one run of ``ctl`` for :func:`lqg_steps`: ``loop`` as :func:`prepare_loop` takes it (indices,
    disturbance, rest readings, quanta, delay); ``acc_idx`` the hand-unit accelerometers' sensor-data rows,
    ``acc_rest`` their readings at rest [m/s^2], ``acc_noise`` ``(n, n_axes)`` their noise [m/s^2];
    ``n_record`` samples of the FOUP estimate kept (as :meth:`controllers.lqg.LQGController.record`)."""
    st, log, par = prepare_loop(None, **loop)
    n_ax = int(par[_NAX])
    d = ctl.design
    if d.n_axes != n_ax:
        raise ValueError(f"LQG has {d.n_axes} axes, the loop {n_ax}")
    par[_DT], par[_LIMIT], par[_ALPHA], par[_GOVERNED] = ctl.dt, ctl.limit, ctl.alpha, 1.0
    par[_GOV:_AUTH] = ctl.governor.parameters()
    if ctl.authority is not None:
        par[_AUTH:_AXES] = np.concatenate([[1.0], ctl.authority.parameters()])
    Af, bf, cf, df = d.accel_filter
    nx, nf = d.F.shape[0], len(bf)
    kp, kd = ctl.centring if ctl.centring is not None else (0.0, 0.0)
    lq = np.concatenate([[nx, nf, kp, kd], ctl.magnet_rest_m, np.asarray(acc_idx, float).ravel(),
                         np.asarray(acc_rest, float).ravel(), d.F.ravel(), d.G.ravel(), d.L.ravel(), d.K.ravel(),
                         np.asarray(Af, float).ravel(), bf, cf, [df], d.foup_acc_rows.ravel(), d.foup_acc_d.ravel()])
    xs = np.zeros(lqg_layout(nx, nf, n_ax)[6] + n_ax * int(par[_DELAY]))
    noise = np.ascontiguousarray(np.asarray(acc_noise, dtype=float).reshape(log.shape[1], n_ax))
    return LQGLoop(st, log, par, lq, xs, noise, np.zeros((int(n_record), n_ax)))


def write_back_lqg(L: LQGLoop, ctl: LQGController) -> None:
    """Leave ``ctl`` (batch 1) as its own steps would have after the samples :func:`lqg_steps` ran: the
    predictor's state, the accelerometer filters, the last currents, the encoder velocity filter, the FOUP
    estimate of the last step, the stroke governor's housing reader and envelope, and the authority gain."""
    m, nx, nf = ctl.n_axes, ctl.xh.shape[1], ctl.xf.shape[2]
    xh, _, xf, _, _, up, _ = lqg_layout(nx, nf, m)
    ctl.xh[0] = L.xs[xh:xh + nx]
    ctl.xf[0] = L.xs[xf:xf + m * nf].reshape(m, nf)
    ctl.u_prev[0] = L.xs[up:up + m]
    _write_back_tails(L.state, np.arange(m) * _TAIL, ctl)
    d = ctl.design
    ctl.foup_acc_estimate[0] = d.foup_acc_rows @ ctl.xh[0] + d.foup_acc_d @ -(d.K @ ctl.xh[0])
