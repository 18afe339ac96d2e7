"""Learn the actuation-VCA current that reproduces an OHT acceleration reference on a scene (ILC).

Composes ``sysid.ilc`` with the twin: the plant is :class:`twin.plant.TwinPlant`, the learning model is
the twin's own linearization (acceleration per coil current, X and Y together), and the result is checked
the way a user would: the learnt current replayed open loop on the scene (control VCAs at zero current).
"""
from __future__ import annotations

from dataclasses import dataclass
from pathlib import Path

import control
import mujoco
import numpy as np
from scipy.constants import g as STANDARD_GRAVITY_MPS2

from controllers.constants import ILC_CRITICAL_RAD_S
from controllers.discrete import DiscreteFilter
from controllers.thesis_models import THESIS_TFS
from sysid.conditioning import HIGHPASS_HZ, TAPER_S, condition_reference, displacement_from_acceleration
from sysid.csvio import read_reference_csv, reference_csv_text, resample
from sysid.ilc import REST_S, ILCResult, acceleration_ilc, convergence, displacement_ilc, saturation_share
from sysid.validation import band_nrmse, nrmse, peak_error
from twin import names
from twin.clamp_stroke import open_loop_clamp, reaches_ends
from twin.errors import InputError
from twin.io import pyplot
from twin.linearize import linearize_frictionless
from twin.plant import TwinPlant, open_loop_rollout
from twin.scenes import disturbance_range_a, has_foup, load_model

#: the bands of a record's displacement said beside a peak made worse [Hz] (of
#: :data:`sysid.conditioning.DISPLACEMENT_BAND_EDGES_HZ`'s): below 3 Hz the magnets' stroke allows ~4 N at most,
#: from 5 Hz they have authority, and above 15 Hz the loops amplify again (the hand unit 1.2-1.7x at 18-40 Hz, and
#: they fill the FOUP's transmission zeros near 30 Hz, docs/robustness_families.md); the last is every band from
#: its lower edge up
SLOW_BAND_HZ = (0.0, 3.0)
AUTHORITY_BAND_HZ = (5.0, 15.0)
ABOVE_CUT_FROM_HZ = AUTHORITY_BAND_HZ[1]
#: the project's reference kinds' shares of X displacement power in those bands (medians over seeds 0-9 per band,
#: the last the sum of its bands' medians; `oht-twin run reference_kinds`, docs/reference_kinds.md; tested against
#: the study), and what the twin DOBC does to their peaks (docs/robustness_families.md)
KIND_SHARES = {"joint-rings": (0.004, 0.938, 0.032, "which the DOBC cuts"),
               "broadband": (0.950, 0.009, 0.000, "where it harms")}

#: D.1 maps displacement error in um to current in A: times 1e6 for m -> A (converted here, once)
D1_SI = THESIS_TFS["D.1"].tf * 1e6
METHODS = ("acceleration", "displacement")
#: rest before and after the record that the learnt current may use [s]: the plant's inverse is not causal (a
#: lightly damped anti-resonance wants current before the motion it makes), so the current starts from rest
#: a little before the record and brings the plant to rest after it, within :data:`sysid.ilc.REST_S` of each end
LEAD_S = 0.25
TAIL_S = 0.25
#: pass band of the ILC's smoothing Q [Hz]: the twin's own linearization is its model, good to well above the
#: 3-15 ms impacts of a recording
BAND_HZ = (0.1, 300.0)
#: with the bearing friction on, learning up to 300 Hz chases the stick-slip's edges (each bearing reversal a
#: step of the friction force): the error grows again after 2-3 iterations (foup_xy, broadband seed 3: NRMSE
#: 1-30 Hz 0.17). 150 Hz converges but cuts the impacts' peaks by up to 24 %; 250 Hz, with the best iteration
#: kept, met the replay targets on every tuning reference. It converges more slowly, so it learns longer
BAND_FRICTION_HZ = (0.1, 250.0)
ITERATIONS = {"acceleration": 6, "displacement": 3}
ITERATIONS_FRICTION = {"acceleration": 10, "displacement": 3}
#: with a model update (``oht-twin ilc --model-update``), the iteration after which the twin's measured response
#: replaces its linearization in 2-40 Hz (:func:`sysid.ilc.measured_response`): by then the current is close to the
#: record's and has its spectrum to measure with
MODEL_UPDATE_AT = 3
#: what an open-loop replay must reach to count as the reference reproduced: NRMSE in 1-30 Hz and the
#: largest peak's error (relative)
REPLAY_NRMSE_MAX = 0.1
REPLAY_PEAK_ERROR_MAX = 0.1
#: a conditioned record asking the hand unit for more displacement than this is refused [m]: the testbed's open loop
#: peaks near 0.8 mm (thesis Figures 4-9 to 4-12), the twin's large-amplitude study goes to 6 mm, and a record in
#: mm/s^2 instead of m/s^2 asks 1000 times its motion
RECORD_DISPLACEMENT_MAX_M = 0.05
#: outside the record, the replay's hand-unit acceleration peak above this share of the record's peak is named
#: (:func:`run_out_warning`)
RUN_OUT_SHARE_MAX = 0.25
#: a conditioned record asking the hand unit for less than this on every axis is named (:func:`small_record_warning`)
#: [m]: the project's references ask 340-870 um, the thesis' open loop 450-870 um (Figures 4-9 to 4-12), and a
#: record in g instead of m/s^2 asks 9.81 times less than its motion
RECORD_DISPLACEMENT_SMALL_M = 50e-6
#: a record asking the hand unit for less than this on every axis has its unit questioned (:func:`small_record_warning`)
#: [m]: a record in g of the thesis' open-loop motion (450-870 um) asks 46-89 um, of 1.5 mm 150 um
RECORD_DISPLACEMENT_UNIT_CHECK_M = 150e-6


@dataclass
class ILCSetup:
    scene: object
    model: mujoco.MjModel
    axes: str
    t: np.ndarray  # plant time grid [s]
    reference: np.ndarray  # (n, n_axes) [m/s^2] on the plant grid: the conditioned reference
    method: str
    iterations: int
    #: rest around the record on the plant grid [s]: the record is ``reference[record]``
    lead_s: float = 0.0
    tail_s: float = 0.0
    #: the record as read and as conditioned, at its own times: (t [s], acc (n, axes) [m/s^2]) each
    raw: tuple | None = None
    conditioned: tuple | None = None
    conditioning: dict | None = None  # :meth:`sysid.conditioning.Conditioned.report`, None if not conditioned
    #: the record's first time as given [s] (``raw`` and ``conditioned`` start at 0; the raw file keeps it)
    record_start_s: float = 0.0
    #: the acceleration ILC's model updated from the twin's measured response after :data:`MODEL_UPDATE_AT`
    model_update: bool = False
    #: the hand-unit displacement the record asks for as conditioning measures it, whether or not the record is
    #: learnt conditioned: (t [s] from 0, x (n, axes) [m]) at the record's times; None where conditioning cannot
    #: read the record
    record_displacement: tuple | None = None
    #: the record as conditioning measures it (:meth:`sysid.conditioning.Conditioned.report`), whether or not it is
    #: learnt conditioned; None where conditioning cannot read the record
    measured: dict | None = None

    @property
    def friction(self) -> bool:
        """Whether the bearing friction is on in the plant the current is learnt and replayed on."""
        return not self.model.opt.disableflags & int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)

    @property
    def record_displacement_peak_m(self) -> dict | None:
        """Per axis, the largest hand-unit displacement the record asks for [m] (None if not measured)."""
        if self.measured is None:
            return None
        return {a: r["displacement_peak_m"] for a, r in self.measured["axes"].items()}

    @property
    def record_displacement_band_shares(self) -> dict | None:
        """Where the record's displacement power sits: ``{"bands_hz": [[lo, hi], ...], "axes": {axis: shares}}``
        over :func:`sysid.conditioning.displacement_bands_hz` at the record's rate, as conditioning reports it
        (None if not measured)."""
        if self.measured is None:
            return None
        return {"bands_hz": self.measured["displacement_bands_hz"],
                "axes": {a: r["displacement_band_shares"] for a, r in self.measured["axes"].items()}}

    @property
    def kept_drift(self) -> dict | None:
        """A record learnt as it is (not conditioned): per axis its offset [m/s^2] and the drift of its plain double
        integral [m] that the ILC is then asked to follow (:func:`unconditioned_warning`); None when conditioned."""
        if self.conditioning is not None or self.measured is None:
            return None
        return {a: {"offset_mps2": r["offset_mps2"], "raw_drift_m": r["raw_drift_m"]}
                for a, r in self.measured["axes"].items()}

    @property
    def record(self) -> slice:
        """Rows of the plant grid that hold the record (between the lead-in and the run-out)."""
        dt = float(self.t[1] - self.t[0])
        lead, tail = int(round(self.lead_s / dt)), int(round(self.tail_s / dt))
        return slice(lead, len(self.t) - tail)

    def record_time(self) -> np.ndarray:
        """The plant grid's times relative to the record's start [s] (negative in the lead-in)."""
        return self.t - self.lead_s

    def reference_files(self) -> dict[str, str]:
        """CSV texts to keep beside the results: the raw record at its own times, and the conditioned one from 0
        (none if not conditioned)."""
        if self.conditioning is None:
            return {}
        t, acc = self.conditioned
        # from the record's start: a clock that starts late (1234.5 s) leaves ~1e-13 s of round-off in each
        # difference, which 15 written digits would show (0.000999999999976353); nine digits below the sample period
        # keep every period a logger writes (2048 Hz: 0.00048828125) and drop that
        digits = 9 + int(np.ceil(-np.log10(float(t[1] - t[0]))))
        return {"reference_raw.csv": reference_csv_text(self.raw[0] + self.record_start_s, self.raw[1]),
                "reference_conditioned.csv": reference_csv_text(np.round(t, digits), acc)}


def prepare_ilc(scene, reference_csv: str | Path, *, method: str = "acceleration",
                iterations: int | None = None, condition: bool = True, highpass_hz: float = HIGHPASS_HZ,
                taper_s: float = TAPER_S, lead_s: float = LEAD_S, tail_s: float = TAIL_S,
                friction: bool = True, model_update: bool = False) -> ILCSetup:
    """Check the scene, the reference CSV and the method before any simulation.

    ``friction``: the bearing friction on while the current is learnt and replayed, as the scenarios play it
    (the testbed as it is); off, the current reproduces the record only on the frictionless twin. The ILC's
    model is the frictionless linearization either way; with friction the acceleration ILC's band ends at 250
    Hz and it runs 10 iterations by default (:data:`BAND_FRICTION_HZ`, :data:`ITERATIONS_FRICTION`); after two
    iterations in a row that do not improve on the best, it goes back to the best with half the step
    (:func:`sysid.ilc.acceleration_ilc`).

    ``condition``: condition the record first (:func:`sysid.conditioning.condition_reference`: offset and
    drift removed, high-passed at ``highpass_hz`` [Hz], tapered over ``taper_s`` [s] at both ends), as a
    measured record needs before a testbed can play it; a reference made by :func:`sysid.reference.oht_reference`
    is conditioned by construction. ``lead_s`` / ``tail_s`` [s] of rest are put before and after the record
    on the plant grid: the learnt current may start before it and settle the plant after it.

    ``model_update``: after iteration :data:`MODEL_UPDATE_AT` the acceleration ILC replaces its model in 2-40 Hz by
    the twin's response measured from that iteration (``model_update_at`` of :func:`sysid.ilc.acceleration_ilc`),
    unless that iteration's current drives the FOUP onto its clamp ends (:func:`clamp_ends_reason`; the model is then
    kept): with the bearing friction on, a broadband record's median replay comes 1.6-3.7x closer
    (docs/disturbance_generation.md).
    """
    if method not in METHODS:
        raise InputError(f"ILC method {method!r} must be one of {', '.join(METHODS)}")
    if model_update and method != "acceleration":
        raise InputError("a model update is for the acceleration ILC; the displacement ILC has no model to update")
    model = load_model(scene, friction=friction)
    t_ref, acc, axes = read_reference_csv(reference_csv)
    for ax in axes:
        if not names.has(model, mujoco.mjtObj.mjOBJ_ACTUATOR, names.disturbance(ax)):
            remedy = ("give it the record's X column alone (time_s,acc_x_mps2), or use a two-axis scene (foup_xy)"
                      if ax == "y" else "the scene drives no X actuation VCA")
            raise InputError(f"{reference_csv}: column acc_{ax}_mps2 has no disturbance_{ax} actuator in this scene: "
                             f"{remedy}")
    dt = float(model.opt.timestep)
    step = float(t_ref[1] - t_ref[0])
    if 1.0 / step < 60.0:
        ms = f"; time_s is in seconds, and a step of {step:g} reads like milliseconds" if step >= 0.1 else ""
        raise InputError(f"{reference_csv}: sample rate {1.0 / step:g} Hz is too low for the 1-30 Hz band (need >= "
                         f"60 Hz){ms}")
    raw, conditioned, report = (t_ref - t_ref[0], acc), None, None
    # the displacement the record asks for, as conditioning measures it (a record learnt as it is too: its own
    # double integral drifts with any offset, which says nothing of its unit)
    try:
        c = condition_reference(t_ref, acc, highpass_hz=highpass_hz, taper_s=taper_s, axes=axes)
    except InputError:
        if condition:
            raise
        c = None  # a record learnt as it is need not be one conditioning takes
    measured = None if c is None else c.report()
    far = {} if measured is None else {a: r["displacement_peak_m"] for a, r in measured["axes"].items()
                                       if r["displacement_peak_m"] > RECORD_DISPLACEMENT_MAX_M}
    if far:
        a, x = next(iter(far.items()))
        raise InputError(f"{reference_csv}: the record asks the hand unit for {1e3 * x:.0f} mm on {a} (1 Hz high-passed; "
                         f"the testbed's open loop peaks near 0.8 mm; refused above "
                         f"{1e3 * RECORD_DISPLACEMENT_MAX_M:g} mm): is acc_{a}_mps2 in m/s^2? mm/s^2 reads 1000x")
    if condition:
        conditioned, report = (c.t, c.acc), measured
        acc = c.acc
    if not (np.isfinite(lead_s) and np.isfinite(tail_s) and lead_s >= 0 and tail_s >= 0):
        raise InputError(f"ILC lead-in {lead_s} s and run-out {tail_s} s must be >= 0")
    if method == "acceleration" and min(lead_s, tail_s) < REST_S:
        raise InputError(f"ILC lead-in {lead_s} s and run-out {tail_s} s must be >= the {REST_S:g} s the current is "
                         f"brought to rest over (sysid.ilc.REST_S), or the record itself is tapered")
    _, ref = resample(t_ref, acc, dt)
    lead, tail = int(round(lead_s / dt)), int(round(tail_s / dt))
    ref = np.vstack([np.zeros((lead, ref.shape[1])), ref, np.zeros((tail, ref.shape[1]))])
    t = np.arange(len(ref)) * dt
    if iterations is None:
        iterations = (ITERATIONS_FRICTION if friction else ITERATIONS)[method]
    if iterations < 1:
        raise InputError(f"iterations = {iterations} must be >= 1")
    if model_update and iterations <= MODEL_UPDATE_AT:
        raise InputError(f"a model update after iteration {MODEL_UPDATE_AT} needs more than {MODEL_UPDATE_AT} "
                         f"iterations, got {iterations}")
    return ILCSetup(scene, model, axes, t, ref, method, iterations, lead * dt, tail * dt, raw, conditioned, report,
                    float(t_ref[0]), model_update, None if c is None else (c.t, c.displacement), measured)


def acceleration_model(model: mujoco.MjModel, axes: str):
    """``f_hz -> (n, n_axes, n_axes)`` hand-unit acceleration per disturbance current, from the linearization
    with the bearing friction off: at rest a Coulomb bearing is stuck, and its linearization would be the stuck
    plant, not the one the record moves."""
    lin = linearize_frictionless(model)

    def frf(f_hz: np.ndarray) -> np.ndarray:
        return lin.response_matrix([names.disturbance(a) for a in axes], names.HAND_UNIT_ACC,
                                   [names.component(a) for a in axes], f_hz)

    return frf, lin


def run_ilc(setup: ILCSetup, *, progress: bool = True) -> dict:
    """Run the ILC, then replay its current open loop on the scene and measure the result."""
    model, axes = setup.model, setup.axes
    inputs = [names.disturbance(a) for a in axes]
    acc_out = [names.reading(names.HAND_UNIT_ACC, a) for a in axes]
    pos_out = [names.hand_unit_pos(a) for a in axes]
    plant = TwinPlant(model, inputs=inputs, outputs=acc_out + pos_out)
    frf, lin = acceleration_model(model, axes)
    info: dict = {}
    if setup.method == "acceleration":
        record, dt = setup.record, plant.dt

        def meets(y: np.ndarray) -> bool:  # the replay targets, as :func:`replay_targets` judges the check
            return all(band_nrmse(y[record, i], setup.reference[record, i], dt) <= REPLAY_NRMSE_MAX
                       and abs(peak_error(y[record, i], setup.reference[record, i])) <= REPLAY_PEAK_ERROR_MAX
                       for i in range(len(axes)))

        res = acceleration_ilc(plant, setup.reference, inputs=inputs, outputs=acc_out, model_frf=frf,
                               iterations=setup.iterations,
                               band_hz=BAND_FRICTION_HZ if setup.friction else BAND_HZ,
                               model_update_at=MODEL_UPDATE_AT if setup.model_update else None,
                               model_update_check=lambda current: clamp_ends_reason(model, current, axes),
                               meets=meets, progress=progress)
    else:
        x_ref = displacement_from_acceleration(setup.reference, plant.dt)
        conv = displacement_convergence(lin, axes)
        info["convergence"] = conv
        wc = conv["critical_rad_s"]

        def controller():
            filters = [DiscreteFilter(D1_SI, plant.dt, "tustin") for _ in axes]
            return lambda e: np.array([flt.step(v) for flt, v in zip(filters, e)])

        res = displacement_ilc(plant, x_ref, inputs=inputs, outputs=pos_out, controller_step=controller,
                               iterations=setup.iterations, lowpass_hz=None if wc is None else wc / (2 * np.pi),
                               progress=progress)
        res.extra["reference_m"] = x_ref
    info.update(replay(model, setup.reference, res.current_a, axes, setup.record))
    return {"result": res, "t": setup.t, "axes": axes, "method": setup.method, "reference": setup.reference,
            "friction": setup.friction,
            "conditioning": setup.conditioning, "raw_reference": setup.raw if setup.conditioning else None,
            "record_displacement_peak_m": setup.record_displacement_peak_m,
            "record_displacement_band_shares": setup.record_displacement_band_shares,
            "record_displacement": setup.record_displacement, "kept_drift": setup.kept_drift,
            "lead_s": setup.lead_s, "tail_s": setup.tail_s, **info}


def clamp_ends_reason(model: mujoco.MjModel, current_a: np.ndarray, axes: str) -> str | None:
    """Why the twin's response measured under ``current_a`` ``(n, len(axes))`` [A] should not replace its
    linearization: the FOUP on its clamp ends there (one open-loop rollout, :func:`open_loop_clamp`), where the
    response is the impacts', not the plant's; None where it stays off them (or the scene has no clamp)."""
    where = _clamp_ends(open_loop_clamp(model, current_a, axes))
    return None if where is None else f"the FOUP on its clamp ends ({where})"


def _clamp_ends(clamp: dict) -> str | None:
    """The axes of ``{axis: {"clamp_travel_peak_m", "clamp_gap_m"}}`` that reach the clamp's ends, with their travel
    against the gap (``x: travel 1089 um of a 930 um gap; ...``); None if none does."""
    hit = {a: m for a, m in clamp.items() if reaches_ends(m)}
    if not hit:
        return None
    return "; ".join(f"{a}: travel {1e6 * m['clamp_travel_peak_m']:.0f} um of a {1e6 * m['clamp_gap_m']:.0f} um gap"
                     for a, m in hit.items())


def displacement_convergence(lin, axes: str) -> dict:
    """Eq D.4 check on the twin's model: ``|1 / (1 + C G)|`` with C = eq D.1 (SI) and G = x_HU / I."""
    f = np.geomspace(0.1, 400.0, 4000)
    c = control.frequency_response(D1_SI, 2 * np.pi * f).complex.ravel()
    out = {}
    for a in axes:
        g = lin.frequency_response(names.disturbance(a), names.hand_unit_pos(a), f)
        conv = convergence(f, c * g)
        out[a] = {"critical_rad_s": conv["critical_rad_s"], "crossings_rad_s": conv["crossings_rad_s"]}
    thesis = convergence(f, c * THESIS_TFS["3.8"].response(f))
    return {"critical_rad_s": out[axes[0]]["critical_rad_s"], "axes": out,
            "thesis_eq_3_8_critical_rad_s": thesis["critical_rad_s"], "thesis_reported_rad_s": ILC_CRITICAL_RAD_S}


def replay(model: mujoco.MjModel, reference: np.ndarray, current_a: np.ndarray, axes: str,
           record: slice = slice(None)) -> dict:
    """The learnt current open loop on the scene (control VCAs at zero): the user's check, over the ``record``
    rows (the lead-in and run-out are reported by their largest hand-unit acceleration)."""
    outputs = [names.reading(names.HAND_UNIT_ACC, a) for a in axes] + [names.hand_unit_pos(a) for a in axes]
    foup = has_foup(model)
    outputs += [names.reading(names.FOUP_ACC, a) for a in axes] if foup else []
    rows = [names.readings(model)[o][1] for o in outputs]
    rollout = open_loop_rollout(model, current_a, axes)  # the readings and the clamp's travel from one run
    rest = open_loop_rollout(model, np.zeros((1, len(axes))), axes)["sensordata"][0, rows]
    y = rollout["sensordata"][:, rows] - rest
    n = len(axes)
    acc, pos = y[:, :n], y[:, n:2 * n]
    dt = float(model.opt.timestep)
    out = {"open_loop": {"acc": acc, "pos": pos, "foup_acc": y[:, 2 * n:] if foup else None}, "metrics": {}}
    outside = np.ones(len(acc), dtype=bool)
    outside[record] = False
    clamp = open_loop_clamp(model, current_a, axes, rollout["qpos"])  # how far the FOUP slid, against its gap
    for i, a in enumerate(axes):
        played, wanted = acc[record, i], reference[record, i]
        m = {"nrmse_1_30hz": band_nrmse(played, wanted, dt),
             "nrmse_raw": nrmse(played, wanted),
             "peak_error": peak_error(played, wanted),
             "hand_unit_acc_peak_mps2": float(np.max(np.abs(played))),
             "reference_peak_mps2": float(np.max(np.abs(wanted))),
             "lead_and_tail_acc_peak_mps2": float(np.max(np.abs(acc[outside, i]))) if outside.any() else 0.0,
             "hand_unit_peak_m": float(np.max(np.abs(pos[:, i]))),
             "current_peak_a": float(np.max(np.abs(current_a[:, i])))}
        if foup:
            m["foup_acc_peak_mps2"] = float(np.max(np.abs(y[:, 2 * n + i])))
        m.update(clamp.get(a, {}))
        out["metrics"][a] = m
    return out


def replay_axis_line(axis: str, check: dict) -> str:
    """``x: NRMSE 1-30 Hz 0.057, peak +0.3 %, hand unit 328 um (record 363 um), FOUP 0.19 m/s^2, current peak 0.72
    A``: one axis of the open-loop replay (``check`` as for :func:`replay_warnings`), the hand unit beside what the
    record asks of it (where measured) and the FOUP where the scene has one."""
    m = check["open_loop_replay"][axis]
    asked = (check.get("record_displacement_peak_m") or {}).get(axis)
    # a record learnt as it is (--no-condition) keeps its drift, which that figure (measured as conditioning
    # measures it) leaves out
    kept = " without its drift" if check.get("kept_drift") else ""
    record = "" if asked is None else f" (record {1e6 * asked:.0f} um{kept})"
    foup = f", FOUP {m['foup_acc_peak_mps2']:.2f} m/s^2" if "foup_acc_peak_mps2" in m else ""
    return (f"{axis}: NRMSE 1-30 Hz {m['nrmse_1_30hz']:.3f}, peak {100 * m['peak_error']:+.1f} %, hand unit "
            f"{1e6 * m['hand_unit_peak_m']:.0f} um{record}{foup}, current peak {m['current_peak_a']:.2f} A")


def authority_text(shares: dict | None) -> str | None:
    """Each axis' share of a record's displacement power below 3 Hz, at 5-15 Hz and above 15 Hz, beside the
    project's kinds' (``shares`` as ``results.json["record_displacement_band_shares"]``); None without a record."""
    if not shares:
        return None
    bands = [tuple(b) for b in shares["bands_hz"]]
    if SLOW_BAND_HZ not in bands or AUTHORITY_BAND_HZ not in bands:
        return None
    i, j = bands.index(SLOW_BAND_HZ), bands.index(AUTHORITY_BAND_HZ)
    above = [k for k, (lo, _) in enumerate(bands) if lo >= ABOVE_CUT_FROM_HZ]
    axes = ", ".join(f"{a} {100 * v[i]:.0f} / {100 * v[j]:.0f} / {100 * sum(v[k] for k in above):.0f} %"
                     for a, v in shares["axes"].items())
    kinds = "; ".join(f"{k} {100 * s:.0f} / {100 * f:.0f} / {100 * u:.0f} %, {what}"
                      for k, (s, f, u, what) in KIND_SHARES.items())
    return (f"this record has {axes} of its displacement power below {SLOW_BAND_HZ[1]:g} Hz / at "
            f"{AUTHORITY_BAND_HZ[0]:g}-{AUTHORITY_BAND_HZ[1]:g} Hz, where the magnets have authority / above "
            f"{ABOVE_CUT_FROM_HZ:g} Hz (the project's kinds, docs/reference_kinds.md: {kinds})")


def replay_line(check: dict) -> str:
    """Every axis of the open-loop replay (:func:`replay_axis_line`), ``; ``-separated."""
    return "; ".join(replay_axis_line(a, check) for a in check["open_loop_replay"])


def replay_targets(metrics: dict) -> dict:
    """Whether the open-loop replay (:func:`replay`'s ``metrics``) is within NRMSE (1-30 Hz)
    :data:`REPLAY_NRMSE_MAX` and a peak within :data:`REPLAY_PEAK_ERROR_MAX` on every axis; ``missed`` holds, per
    axis that is not, the quantities it misses."""
    missed = {}
    for a, m in metrics.items():
        out = {k: m[k] for k, bad in (("nrmse_1_30hz", m["nrmse_1_30hz"] > REPLAY_NRMSE_MAX),
                                      ("peak_error", abs(m["peak_error"]) > REPLAY_PEAK_ERROR_MAX)) if bad}
        if out:
            missed[a] = out
    return {"nrmse_1_30hz_max": REPLAY_NRMSE_MAX, "peak_error_max": REPLAY_PEAK_ERROR_MAX, "met": not missed,
            "missed": missed}


def replay_warning(targets: dict, metrics: dict, saturation_fraction: float) -> str | None:
    """One line for a replay that misses its targets (None if it meets them): what it misses on which axis, the
    hand unit's peak, and the current's time at its limit when the record asks more than the coil gives."""
    if targets["met"]:
        return None
    parts = []
    for a, miss in targets["missed"].items():
        # four digits: a miss by less than 0.0005 would print as the limit itself
        what = [f"NRMSE 1-30 Hz {miss['nrmse_1_30hz']:.4f}" if "nrmse_1_30hz" in miss else "",
                f"peak {100 * miss['peak_error']:+.1f} %" if "peak_error" in miss else ""]
        parts.append(f"{a}: {', '.join(w for w in what if w)} (hand unit peak {1e6 * metrics[a]['hand_unit_peak_m']:.0f} um)")
    why = ""
    if saturation_fraction > 0.01:
        why = (f"; the current sits at its limit on {100 * saturation_fraction:.0f} % of samples: the record asks "
               f"more than the actuation VCA gives")
    return (f"warning: the twin does not reproduce the record (open-loop replay: NRMSE 1-30 Hz <= "
            f"{targets['nrmse_1_30hz_max']:g} and peak within {100 * targets['peak_error_max']:g} % wanted): "
            f"{'; '.join(parts)}{why}")


def clamp_warning(metrics: dict, what: str = "the record") -> str | None:
    """One line when the open-loop replay (:func:`replay`'s ``metrics``, or any ``{axis: {"clamp_travel_peak_m",
    "clamp_gap_m"}}``) drives the FOUP onto its clamp ends on some axis: ``what`` (the record, the disturbance)
    is beyond the twin's linear range, and its FOUP peaks there are impacts; None otherwise (or for a scene
    without a clamp)."""
    where = _clamp_ends(metrics)
    if where is None:
        return None
    return (f"warning: {what} drives the FOUP onto its clamp ends open loop ({where}): beyond the twin's linear "
            f"range, where its FOUP peaks are impacts (docs/calibration.md)")


def _largest_ask(check: dict) -> tuple[str, float] | None:
    """The axis whose displacement the record asks most of and that displacement [m] (``check``'s
    ``record_displacement_peak_m``), None without one."""
    asked = check.get("record_displacement_peak_m") or {}
    return max(asked.items(), key=lambda item: item[1]) if asked else None


def _asks_almost_nothing(check: dict) -> bool:
    """Whether the record asks the hand unit for less than :data:`RECORD_DISPLACEMENT_SMALL_M` on every axis."""
    largest = _largest_ask(check)
    return largest is not None and largest[1] < RECORD_DISPLACEMENT_SMALL_M


def small_record_warning(check: dict) -> str | None:
    """One line when the record asks the hand unit for less than :data:`RECORD_DISPLACEMENT_UNIT_CHECK_M` on every
    axis (``check`` as for :func:`replay_warnings`: its ``record_displacement_peak_m``, measured as conditioning does
    also for a record learnt as it is; None without it): a unit to check, with the motion the record would ask in
    g, and below :data:`RECORD_DISPLACEMENT_SMALL_M` a motion so small that the bearing's stick-slip shapes it."""
    largest = _largest_ask(check)
    if largest is None or largest[1] >= RECORD_DISPLACEMENT_UNIT_CHECK_M:
        return None
    a, x = largest
    small = ", and a motion this small the bearing's stick-slip shapes" if _asks_almost_nothing(check) else ""
    return (f"warning: the record asks the hand unit for {1e6 * x:.0f} um at most ({a}; the testbed's open loop peaks "
            f"near 800 um{small}): is acc_{a}_mps2 in m/s^2? a record in g reads 9.81x smaller (in g, this one would "
            f"ask {1e6 * STANDARD_GRAVITY_MPS2 * x:.0f} um)")


def quiet_axis_warning(check: dict) -> str | None:
    """One line when the record asks the hand unit for less than :data:`RECORD_DISPLACEMENT_SMALL_M` on some axis
    but not on all (``check`` as for :func:`replay_warnings`) and the replay misses its targets on that axis: the
    bearing's stick-slip shapes a motion that small (a channel of sensor noise alone, say), and the ILC chases
    what it cannot reproduce. None otherwise."""
    asked = check.get("record_displacement_peak_m") or {}
    if not asked or max(asked.values()) < RECORD_DISPLACEMENT_SMALL_M:
        return None  # every axis small: :func:`small_record_warning` says it
    missed = check.get("replay_targets", {}).get("missed", {})
    quiet = [a for a, x in asked.items() if x < RECORD_DISPLACEMENT_SMALL_M and a in missed]
    if not quiet:
        return None
    loud = max(asked, key=asked.get)
    replay = check["open_loop_replay"]
    where = "; ".join(f"{a}: {1e6 * asked[a]:.0f} um asked, {1e6 * replay[a]['hand_unit_peak_m']:.0f} um replayed"
                      for a in quiet)
    alone = ("a record of x alone (columns time_s,acc_x_mps2) plays x only" if quiet == ["y"] else
             "a record of y alone cannot be played")
    return (f"warning: the record asks almost no motion on {', '.join(quiet)} ({where}) beside {1e6 * asked[loud]:.0f} "
            f"um on {loud}: the bearing's stick-slip shapes a motion that small (a channel of sensor noise alone?), "
            f"and the replay does not follow it; {alone}")


def unconditioned_warning(check: dict) -> str | None:
    """One line for a record learnt as it is (``--no-condition``; ``check["kept_drift"]``) whose plain double
    integral drifts by more than :data:`RECORD_DISPLACEMENT_MAX_M` on some axis: an offset or a sensor's drift kept
    in the record asks the hand unit to travel away, which no testbed plays from rest (the ILC then rides its
    current's limit to follow it). None otherwise."""
    far = {a: k for a, k in (check.get("kept_drift") or {}).items()
           if abs(k["raw_drift_m"]) > RECORD_DISPLACEMENT_MAX_M}
    if not far:
        return None
    where = "; ".join(f"{a}: offset {k['offset_mps2']:+.3g} m/s^2, its double integral "
                      f"{1e3 * k['raw_drift_m']:+.0f} mm at the end" for a, k in far.items())
    return (f"warning: learnt as it is (--no-condition), the record drifts ({where}): no testbed plays that from "
            f"rest; without --no-condition its offset, trend and drift are removed")


def displacement_warning(check: dict) -> str | None:
    """One line when the replay's hand-unit peak differs from the displacement peak the record asks for (its
    ``record_displacement_peak_m``, as conditioning measures it) by more than :data:`REPLAY_PEAK_ERROR_MAX` on some
    axis (``check`` as for :func:`replay_warnings`; None without it): the targets are on the acceleration in 1-30
    Hz, and what the record's displacement holds below that band is not among them, while the scenarios score the
    hand unit's displacement."""
    asked = check.get("record_displacement_peak_m") or {}
    if unconditioned_warning(check) is not None:
        return None  # learnt as it is, the record drifts: that warning says why the hand unit is off
    off = {a: m["hand_unit_peak_m"] / asked[a] - 1.0 for a, m in check["open_loop_replay"].items()
           if asked.get(a, 0.0) > 0}
    off = {a: v for a, v in off.items() if abs(v) > REPLAY_PEAK_ERROR_MAX}
    if not off:
        return None
    where = "; ".join(f"{a}: {1e6 * check['open_loop_replay'][a]['hand_unit_peak_m']:.0f} um against "
                      f"{1e6 * asked[a]:.0f} um ({100 * v:+.0f} %)" for a, v in off.items())
    why = ("the displacement ILC low-passes what it learns above its critical frequency"
           if check.get("method") == "displacement" else
           "the acceleration is learnt in band, the slow motion below it is not")
    return (f"warning: the replay's hand-unit displacement peak is off the record's ({where}): {why}, and the "
            f"scenarios score the displacement (open loop and controllers play the same current, so their comparison "
            f"holds)")


def run_out_warning(check: dict) -> str | None:
    """One line when the learnt current moves the hand unit outside the record (the lead-in and run-out the current
    is brought to rest in) harder than :data:`RUN_OUT_SHARE_MAX` of the record's own peak on some axis (``check``
    as for :func:`replay_warnings`): a scenario plays that motion too. None otherwise."""
    # an axis the record leaves still has no peak to compare with
    loud = {a: m for a, m in check["open_loop_replay"].items() if m["reference_peak_mps2"] > 0
            and m["lead_and_tail_acc_peak_mps2"] > RUN_OUT_SHARE_MAX * m["reference_peak_mps2"]}
    if not loud:
        return None
    where = "; ".join(f"{a}: {m['lead_and_tail_acc_peak_mps2']:.3g} m/s^2, "
                      f"{100 * m['lead_and_tail_acc_peak_mps2'] / m['reference_peak_mps2']:.0f} % of the record's peak"
                      for a, m in loud.items())
    why = ("it is learnt over the whole run and not brought to rest" if check.get("method") == "displacement" else
           f"it is learnt over the whole run and brought to rest over its first and last {1e3 * REST_S:.0f} ms")
    return (f"warning: outside the record the learnt current still moves the hand unit ({where}): {why}; a scenario "
            f"plays that motion too")


def replay_warnings(check: dict) -> list[str]:
    """The warning lines of an open-loop replay check (``open_loop_replay``, ``replay_targets``,
    ``saturation_fraction`` and ``conditioning``, as :func:`ilc_report` and :func:`twin.disturbance.record_check`
    hold them): a record learnt as it is that drifts away (:func:`unconditioned_warning`), a record that asks
    almost no motion (:func:`small_record_warning`) or none on one axis (:func:`quiet_axis_warning`), the record
    not reproduced (:func:`replay_warning`), its displacement not (:func:`displacement_warning`), a loud lead-in or
    run-out (:func:`run_out_warning`), the FOUP on its clamp ends (:func:`clamp_warning`)."""
    lines = (unconditioned_warning(check), small_record_warning(check), quiet_axis_warning(check),
             replay_warning(check["replay_targets"], check["open_loop_replay"], check["saturation_fraction"]),
             displacement_warning(check), run_out_warning(check), clamp_warning(check["open_loop_replay"]))
    return [w for w in lines if w is not None]


def model_update_hint(check: dict, option: str) -> str | None:
    """One line for a record the ILC without a model update did not reproduce (``check`` as for
    :func:`replay_warnings`), where learning on the twin's measured response may: the current not at its limit and
    the replay's FOUP off its clamp ends (on them the update would keep the linearization; it judges the current of
    its own iteration, which may still differ); ``option`` is the command's flag for it. None otherwise, and for a
    record that asks almost no motion (less than :data:`RECORD_DISPLACEMENT_SMALL_M` on every axis: its unit, not
    the model, is the first thing to check)."""
    if (check["replay_targets"]["met"] or check["saturation_fraction"] > 0.01
            or clamp_warning(check["open_loop_replay"]) is not None or _asks_almost_nothing(check)):
        return None
    if check.get("iterations", MODEL_UPDATE_AT + 1) <= MODEL_UPDATE_AT:  # too few for the update to come in
        return (f"hint: {check['iterations']} learning iteration{'s' if check['iterations'] > 1 else ''} may be too "
                f"few (--iterations; {ITERATIONS_FRICTION['acceleration']} by default with the friction on), and "
                f"{option} learns on the twin's measured response after iteration {MODEL_UPDATE_AT}")
    return (f"hint: {option} learns on the twin's measured response after iteration {MODEL_UPDATE_AT}, which brought "
            f"broadband records 1.6-3.7x closer (docs/disturbance_generation.md)")


def no_progress_warning(report: dict) -> str | None:
    """One line when no learning iteration improved on the first (:func:`ilc_report`'s ``lowest_error_iteration``
    0): the error grew from there, which the ILC's linear model does not expect (a record beyond the twin's linear
    range, typically); None otherwise."""
    err = report.get("rms_error_mps2") if report["method"] == "acceleration" else report.get("rms_error_m")
    if report.get("lowest_error_iteration", report.get("best_iteration")) != 0 or report["iterations"] < 2:
        return None
    unit = "m/s^2" if report["method"] == "acceleration" else "m"
    # what the record asks of the hand unit (as conditioning measures it), else what the replay reached
    asked = report.get("record_displacement_peak_m")
    hu = max(asked.values()) if asked else max(m["hand_unit_peak_m"] for m in report["open_loop_replay"].values())
    return (f"warning: no iteration improved on the first (the error grew to {max(err[1:-1]):.4g} {unit}): the ILC's "
            f"linear model does not describe what this record asks of the twin (hand unit to {1e6 * hu:.0f} um; with "
            f"a FOUP the linear range ends near 0.9 mm, docs/calibration.md)")


def saturation_fraction(model: mujoco.MjModel, current_a: np.ndarray, axes: str) -> float:
    """Share of samples with some axis's disturbance current at its actuator's limit
    (:func:`sysid.ilc.saturation_share`, as the ILC counts it)."""
    rng = disturbance_range_a(model, axes)
    return saturation_share(current_a, rng[:, 0], rng[:, 1])


def ilc_report(run: dict, scene: str) -> dict:
    res: ILCResult = run["result"]
    rep = {"scene": scene, "method": run["method"], "axes": run["axes"],
           "rms_error_mps2" if run["method"] == "acceleration" else "rms_error_m": res.rms_error,
           "rms_error_axes": res.rms_error_axes, "iterations": len(res.rms_error) - 1,
           "last_iteration_open_loop": True, "saturation_fraction": res.saturation_fraction,
           "open_loop_replay": run["metrics"], "conditioning": run.get("conditioning"),
           "record_displacement_peak_m": run.get("record_displacement_peak_m"),
           "record_displacement_band_shares": run.get("record_displacement_band_shares"),
           "kept_drift": run.get("kept_drift"),
           "lead_s": run["lead_s"], "tail_s": run["tail_s"], "friction": run["friction"],
           **{k: v for k, v in res.extra.items() if k != "reference_m"}}
    rep["replay_targets"] = replay_targets(run["metrics"])
    if run["method"] == "displacement":
        # the contract's acceleration error, for the final open-loop profile
        rep["rms_error_mps2"] = [float(np.sqrt(np.mean((run["open_loop"]["acc"] - run["reference"]) ** 2)))]
        rep["convergence"] = run["convergence"]
    return rep


def _headroom(ax, share: float) -> None:
    """Room above a panel's data, ``share`` of its span, for a legend in its upper corner."""
    lo, hi = ax.get_ylim()
    ax.set_ylim(lo, hi + share * (hi - lo))


def ilc_figure(run: dict, title: str):
    """Reference vs the replayed open-loop acceleration per axis, the hand unit's displacement against what the
    record asks of it, and the error per iteration."""
    plt = pyplot()

    res: ILCResult = run["result"]
    axes, t = run["axes"], run["t"] - run["lead_s"]  # the record starts at 0
    fig, rows = plt.subplots(len(axes) + 2, 1, figsize=(9, 2.6 * (len(axes) + 2)))
    raw = run.get("raw_reference")
    for ax, (i, a) in zip(rows, enumerate(axes)):
        m = run["metrics"][a]
        if raw is not None:
            ax.plot(raw[0], raw[1][:, i], "-", color="0.7", lw=1.0, label="record as given")
        ax.plot(t, run["reference"][:, i], "k-", lw=1.0, label="reference (conditioned)" if raw is not None
                else "reference")
        ax.plot(t, run["open_loop"]["acc"][:, i], "r-", lw=0.8, alpha=0.85, label="twin, learnt current, open loop")
        ax.set_ylabel(f"a_HU,{a} [m/s^2]")
        ax.set_title(f"{a}: NRMSE (1-30 Hz) {m['nrmse_1_30hz']:.3f}, peak {100 * m['peak_error']:+.1f} %, "
                     f"hand unit {1e6 * m['hand_unit_peak_m']:.0f} um", fontsize=9)
        ax.grid(True, alpha=0.3)
    _headroom(rows[0], 0.45)  # the legend's three lines above the data, not over it
    rows[0].legend(loc="upper right", fontsize=8)
    # what the scenarios score: the hand unit's displacement, beside the record's (high-passed, as measured)
    disp, asked = rows[len(axes)], run.get("record_displacement")
    for i, (a, colour) in enumerate(zip(axes, ("r", "b"))):
        if asked is not None:
            disp.plot(asked[0], 1e6 * asked[1][:, i], "k--" if i == 0 else "k:", lw=1.0, label=f"record, {a}")
        disp.plot(t, 1e6 * run["open_loop"]["pos"][:, i], f"{colour}-", lw=0.8, label=f"twin, open loop, {a}")
    disp.set_title("hand-unit displacement: what the record asks (its double integral, high-passed as conditioning "
                   "does) and the replay", fontsize=9)
    disp.set_ylabel("hand unit [um]")
    disp.set_xlabel("time [s]")
    _headroom(disp, 0.25)
    disp.legend(loc="upper right", fontsize=8, ncol=2)
    disp.grid(True, alpha=0.3)
    err = res.rms_error
    unit = "m/s^2" if run["method"] == "acceleration" else "m"
    rows[-1].semilogy(range(len(err) - 1), err[:-1], "bo-", label="iteration")
    rows[-1].semilogy([len(err) - 1], [err[-1]], "rs", label="open-loop check")
    kept = res.extra.get("best_iteration")
    if kept is not None:  # the iteration whose current the check replays
        rows[-1].semilogy([kept], [err[kept]], "o", mfc="none", mec="g", ms=11, mew=1.5, label=f"kept ({kept})")
    rows[-1].set_xlabel("iteration")
    rows[-1].set_ylabel(f"RMS error [{unit}]")
    rows[-1].legend(fontsize=8)
    rows[-1].grid(True, which="both", alpha=0.3)
    fig.suptitle(title)
    fig.tight_layout()
    return fig
