"""Iterative learning control: convergence theory, learning on a linear plant, and the twin replay check."""

import control
import mujoco
import numpy as np
import pytest
from scipy import signal

from conftest import SCENE_FILES, read_result, run_cli
from controllers.discrete import DiscreteFilter
from controllers.thesis_models import THESIS_TFS
from sysid import ilc as ilc_module
from sysid.csvio import reference_csv_text
from sysid.ilc import (
    MIN_GAIN_SHARE,
    REST_S,
    acceleration_ilc,
    convergence,
    measured_coherence,
    measured_response,
    pseudo_inverse,
)
from sysid.linear_plant import LinearPlant
from sysid.plant import InputError, run_open_loop
from sysid.reference import oht_reference
from twin.cli import _backtracked, _kept
from twin.learn_disturbance import (
    D1_SI,
    LEAD_S,
    TAIL_S,
    displacement_warning,
    model_update_hint,
    no_progress_warning,
    prepare_ilc,
    quiet_axis_warning,
    replay_axis_line,
    run_ilc,
    run_out_warning,
    small_record_warning,
    unconditioned_warning,
)


def test_the_pseudo_inverse_is_numpys_on_regular_near_singular_and_singular_matrices():
    """The ILC's model inverse: numpy's SVD pseudo-inverse to round-off (measured 8e-16 of the largest entry on
    foup_xy's 262k bins), on well-conditioned, rank-deficient, nearly singular and zero matrices of 1 and 2
    axes."""
    rng = np.random.default_rng(3)
    regular = rng.normal(size=(500, 2, 2)) + 1j * rng.normal(size=(500, 2, 2))
    odd = np.array([[[1, 2], [2, 4]], [[0, 0], [0, 0]], [[1, 0], [0, 1e-14]], [[1e-9, 0], [0, 2e-9]]], complex)
    for G in (regular, odd, regular[:, :1, :1], np.zeros((3, 1, 1), complex)):
        want = np.linalg.pinv(G)
        assert np.max(np.abs(pseudo_inverse(G) - want)) <= 1e-12 * max(np.max(np.abs(want)), 1.0)
    # regular but ill-conditioned (condition number 1e8), on the LU path: LU and SVD agree to about kappa * eps
    # (measured 1.5e-8 of the largest entry; held at 2 kappa eps = 4.4e-8)
    u, _, vh = np.linalg.svd(regular[:50])
    ill = u @ (np.array([1.0, 1e-8])[:, None] * vh)
    want = np.linalg.pinv(ill)
    assert np.max(np.abs(pseudo_inverse(ill) - want)) <= 2 * 1e8 * np.finfo(float).eps * np.max(np.abs(want))


def test_convergence_boundary_of_a_double_integrator_loop():
    # CG = -k / w^2: |1 + CG| < 1 exactly when w^2 > k / 2
    k = 5000.0
    f = np.linspace(1, 100, 20000)
    conv = convergence(f, -k / (2 * np.pi * f) ** 2)
    assert conv["critical_rad_s"] == pytest.approx(np.sqrt(k / 2), rel=1e-4)


def test_d1_with_eq_3_8_enters_the_unit_circle_near_the_thesis_216_rad_s():
    """Appendix D: 216 rad/s. With D.1 in A/um and eq 3.8 read as m per A (um/A times 1e-6), the crossing
    is at 208 rad/s; the 4 % gap is the thesis' plot reading / its own model variant."""
    f = np.geomspace(1, 200, 20000)
    cg = control.frequency_response(D1_SI, 2 * np.pi * f).complex.ravel() * THESIS_TFS["3.8"].response(f)
    assert convergence(f, cg)["critical_rad_s"] == pytest.approx(216.0, rel=0.05)


def test_discrete_filters_keep_dc_gain_and_map_poles_by_exp_st():
    dt = 1e-4
    lp = control.tf([50.0], [1.0, 50.0])
    for method in ("tustin", "zoh"):
        flt = DiscreteFilter(lp, dt, method)
        y = [flt.step(1.0) for _ in range(4000)]
        assert y[-1] == pytest.approx(1.0, rel=1e-6)
    zoh = DiscreteFilter(lp, dt, "zoh")
    assert np.linalg.eigvals(zoh.A)[0] == pytest.approx(np.exp(-50.0 * dt), rel=1e-12)


def _acc_plant():
    # eq 3.14 (current -> hand-unit acceleration, thesis units) as the plant
    return LinearPlant(THESIS_TFS["3.14"].tf, 1e-3, ["disturbance_x"], ["hand_unit_acc_x"])


@pytest.mark.parametrize("gain_error,feedback", [(1.0, 0.0), (1.3, 0.0), (1.0, 0.002)])
def test_acceleration_ilc_error_falls_on_a_linear_plant(gain_error, feedback):
    t, acc = oht_reference(5, duration_s=3.0, axes="x")
    plant = _acc_plant()
    tf = THESIS_TFS["3.14"]

    def model(f):  # a model off by a gain and a 5 degree phase
        return (gain_error * tf.response(f) * np.exp(-1j * np.radians(5.0)))[:, None, None]

    # the learning itself, without the rest window at the ends (tested on the twin, test_foreign_references)
    res = acceleration_ilc(plant, acc, inputs=["disturbance_x"], outputs=["hand_unit_acc_x"], model_frf=model,
                           iterations=5, feedback_gain=feedback, progress=False, rest_s=0.0)
    err = np.array(res.rms_error)
    # what is left: the reference's content beyond Q's 150 Hz band, and the model's 5 degree / 30 % error
    # (measured with the exact gain: 0.243 -> 0.005 m/s^2 in 3 iterations, 0.4 % of the reference's RMS)
    assert err[-1] < 0.05 * err[0] and err[-1] < 0.02 * np.std(acc)
    assert np.all(np.diff(err[:3]) < 0)  # error recorded and decreasing while it learns
    if feedback == 0:  # every iteration is open loop: the written profile is the best one seen
        assert err[-1] <= err[:-1].min() * 1.0001


def test_the_kept_iteration_is_the_lowest_error_one_whose_replay_meets_the_callers_targets():
    """The learning minimises the full-band RMS error; the targets a caller judges a replay by may differ (a band,
    a peak). With ``meets`` the check keeps the lowest-error iteration whose run and open-loop check meet them,
    where one does; learning goes on from the lowest-error one either way, so the errors per iteration are the
    same. Stood in for by a target the later, better iterations miss (an error above a floor between iterations
    2 and 3); a target nothing meets keeps the lowest-error iteration."""
    t, acc = oht_reference(5, duration_s=3.0, axes="x")
    tf = THESIS_TFS["3.14"]

    def run(meets=None):
        return acceleration_ilc(_acc_plant(), acc, inputs=["disturbance_x"], outputs=["hand_unit_acc_x"],
                                model_frf=lambda f: tf.response(f)[:, None, None], iterations=5, progress=False,
                                rest_s=0.0, meets=meets)

    plain = run()
    err = np.array(plain.rms_error[:-1])
    assert plain.extra["best_iteration"] == plain.extra["lowest_error_iteration"] == int(np.argmin(err))
    assert not plain.extra["kept_for_targets"]
    floor = 0.5 * (err[2] + err[3])
    judged = []

    def above_floor(y):
        judged.append(float(np.sqrt(np.mean((acc - y) ** 2))))
        return judged[-1] > floor

    kept = run(above_floor)
    assert kept.rms_error[:-1] == plain.rms_error[:-1]  # the same learning
    assert kept.extra["best_iteration"] == 2 and kept.extra["kept_for_targets"]
    assert kept.extra["lowest_error_iteration"] == plain.extra["best_iteration"]
    assert kept.rms_error[-1] == pytest.approx(err[2], rel=1e-9)  # the check replays iteration 2 (open loop)
    assert len(judged) == len(err) + 1  # each iteration's run, then one check
    nothing = run(lambda y: False)
    assert nothing.extra["best_iteration"] == plain.extra["best_iteration"] and not nothing.extra["kept_for_targets"]
    assert nothing.rms_error == plain.rms_error


def test_a_candidate_whose_open_loop_check_misses_gives_way_to_the_next_and_no_check_runs_twice(monkeypatch):
    """Every iteration's own run meets the stood-in targets, the checks (the calls after the learning runs) do not,
    or only the second does: the second-lowest-error iteration is kept after two checks; where no check meets, the
    lowest-error iteration is kept and its check, run as the first candidate, is not run again."""
    t, acc = oht_reference(5, duration_s=3.0, axes="x")
    tf = THESIS_TFS["3.14"]
    runs = []
    real_run = ilc_module._run
    monkeypatch.setattr(ilc_module, "_run", lambda *a, **k: runs.append(1) or real_run(*a, **k))

    def run(passing_check):
        runs.clear()
        calls = []

        def meets(y):
            calls.append(1)
            return len(calls) <= 5 or len(calls) - 5 == passing_check

        res = acceleration_ilc(_acc_plant(), acc, inputs=["disturbance_x"], outputs=["hand_unit_acc_x"],
                               model_frf=lambda f: tf.response(f)[:, None, None], iterations=5, progress=False,
                               rest_s=0.3, meets=meets)
        return res, len(calls), len(runs)

    plain = acceleration_ilc(_acc_plant(), acc, inputs=["disturbance_x"], outputs=["hand_unit_acc_x"],
                             model_frf=lambda f: tf.response(f)[:, None, None], iterations=5, progress=False,
                             rest_s=0.3)
    order = np.argsort(plain.rms_error[:-1])  # the candidates, lowest error first
    second, judged, stepped = run(passing_check=2)
    assert second.extra["best_iteration"] == order[1] and second.extra["kept_for_targets"]
    assert (judged, stepped) == (5 + 2, 5 + 2)
    none, judged, stepped = run(passing_check=None)
    assert none.extra["best_iteration"] == order[0] == plain.extra["best_iteration"]
    assert not none.extra["kept_for_targets"]
    assert (judged, stepped) == (5 + 5, 5 + 5)  # one check per candidate, the lowest-error one's reused
    assert none.rms_error == plain.rms_error and np.array_equal(none.current_a, plain.current_a)


def test_a_diverging_full_step_is_halved_from_the_best_until_it_converges_and_learning_stops_when_none_helps():
    """A model 0.3x the plant's gain: the full step (0.8 / 0.3 = 2.7x the plant's inverse) diverges (measured 2.10 ->
    3.57 -> 6.09 m/s^2). After two such iterations the ILC goes back to the best with half the step, then a quarter,
    and converges (0.748, ..., 0.0163, 0.8 % of the first); once no step down to 1/16 of the gain improves it stops
    (18 of 30 iterations) and the check replays the best. With patience 1 it goes back after the first rise."""
    t, acc = oht_reference(5, duration_s=3.0, axes="x")
    tf = THESIS_TFS["3.14"]

    def model(f):
        return (0.3 * tf.response(f) * np.exp(-1j * np.radians(5.0)))[:, None, None]

    def learn(patience):
        return acceleration_ilc(_acc_plant(), acc, inputs=["disturbance_x"], outputs=["hand_unit_acc_x"],
                                model_frf=model, iterations=30, progress=False, rest_s=0.0, patience=patience)

    res = learn(2)
    err = res.rms_error
    assert err[0] < err[1] < err[2] and err[3] < err[0]
    assert min(err[:-1]) < 0.016 * err[0]
    assert res.extra["stopped_early"] and len(err) < 31
    assert res.extra["final_learning_gain"] < MIN_GAIN_SHARE * res.extra["learning_gain"]
    assert err[-1] == pytest.approx(min(err[:-1]), rel=1e-12)  # the check is the best iteration's run
    once = learn(1).rms_error
    assert once[1] > once[0] > once[2]


def _replay_independently(scene_file, current_csv, reference_csv):
    """What a user does: play current.csv on the plain scene (control VCAs at 0), read hand_unit_acc."""
    cur = np.loadtxt(current_csv, delimiter=",", skiprows=1, ndmin=2)
    ref = np.loadtxt(reference_csv, delimiter=",", skiprows=1, ndmin=2)
    model = mujoco.MjModel.from_xml_path(str(scene_file))
    # the bearing friction on, as `oht-twin ilc` learns the current and the scenarios play it
    model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    axes = "xy"[:cur.shape[1] - 1]
    acts = [model.actuator(f"disturbance_{a}").id for a in axes]
    adr = model.sensor_adr[model.sensor("hand_unit_acc").id]
    mujoco.mj_forward(model, data)
    rest = data.sensordata[adr:adr + 2].copy()
    out = np.empty((len(cur), len(axes)))
    for k in range(len(cur)):
        data.ctrl[acts] = cur[k, 1:]
        mujoco.mj_step(model, data)
        out[k] = data.sensordata[adr:adr + len(axes)] - rest[:len(axes)]
    t = cur[:, 0]
    ref_on_t = np.column_stack([np.interp(t, ref[:, 0] - ref[0, 0], ref[:, 1 + i]) for i in range(len(axes))])
    return t, out, ref_on_t


@pytest.mark.slow
def test_ilc_on_an_unseen_reference_replays_open_loop_on_the_scene_file(tmp_path, capfd):
    """The ILC's replay, checked without our code on the scene file with its bearing friction on (as `ilc` learns
    by default): measured NRMSE (1-30 Hz) 0.016 / 0.055 and largest peaks within 0.005 % / 0.70 % on X / Y; held
    at about twice that."""
    t, acc = oht_reference(20261213, duration_s=3.0)  # a seed no development run used
    ref_csv = tmp_path / "reference.csv"
    ref_csv.write_text(reference_csv_text(t, acc))
    out = tmp_path / "run"
    proc = run_cli(capfd, "ilc", "foup_xy", "--reference-acc", ref_csv, "--out", out, "--quiet")
    assert proc.returncode == 0, proc.stderr
    report = read_result(out / "ilc.json")
    assert len(report["rms_error_mps2"]) == report["iterations"] + 1
    t_cur, y, ref = _replay_independently(SCENE_FILES["foup_xy"], out / "current.csv", ref_csv)
    dt = t_cur[1] - t_cur[0]
    sos = signal.butter(4, [1.0, 30.0], btype="bandpass", fs=1.0 / dt, output="sos")
    for i in range(2):
        yb, rb = signal.sosfiltfilt(sos, y[:, i]), signal.sosfiltfilt(sos, ref[:, i])
        nrmse = np.sqrt(np.mean((yb - rb) ** 2)) / np.sqrt(np.mean(rb**2))
        assert nrmse <= (0.035, 0.11)[i]
        assert abs(np.max(np.abs(y[:, i])) / np.max(np.abs(ref[:, i])) - 1) <= (0.0003, 0.0125)[i]
    # the hand unit moves as the thesis' open-loop runs do (~800 um); the twin's FOUP sees far less than
    # the thesis' 4-6 m/s^2 (docs/known_gaps.md)
    hu = report["open_loop_replay"]["x"]["hand_unit_peak_m"]
    assert 500e-6 < hu < 1100e-6


@pytest.mark.slow
def test_displacement_ilc_reduces_the_displacement_error_and_reports_the_critical_frequency(tmp_path):
    t, acc = oht_reference(2, duration_s=2.0, axes="x")
    p = tmp_path / "ref.csv"
    p.write_text(reference_csv_text(t, acc))
    run = run_ilc(prepare_ilc("hand_unit_x", p, method="displacement", iterations=3), progress=False)
    err = run["result"].rms_error
    assert err[1] < err[0] and err[2] < err[1]  # eq D.4: shrinks below the critical frequency
    conv = run["convergence"]
    assert conv["critical_rad_s"] == pytest.approx(70.35, rel=0.02)  # measured 70.35 rad/s on hand_unit_x
    assert conv["thesis_eq_3_8_critical_rad_s"] == pytest.approx(216.0, rel=0.05)


def test_ilc_cli_refuses_bad_input(tmp_path, capfd):
    t, acc = oht_reference(0, duration_s=2.0)
    p = tmp_path / "ref_xy.csv"
    p.write_text(reference_csv_text(t, acc))
    bad = tmp_path / "bad.csv"
    bad.write_text("time_s,acc_q\n0,1\n")
    # the same record in mm/s^2 (its 0.7 mm hand unit read as 700 mm), and its X column at 500 Hz timed in ms
    mm, ms = tmp_path / "mm.csv", tmp_path / "ms.csv"
    mm.write_text(reference_csv_text(t, 1000.0 * acc))
    ms.write_text(reference_csv_text(1000.0 * t[::2], acc[::2, :1]))
    for args, needle in ((["hand_unit_x", "--reference-acc", str(p)], "disturbance_y actuator in this scene: give it "
                                                                      "the record's X column alone"),
                         (["foup_x", "--reference-acc", str(bad)], "header"),
                         (["foup_x", "--reference-acc", str(p), "--method", "magic"], "method"),
                         (["foup_xy", "--reference-acc", str(mm)], "is acc_x_mps2 in m/s^2? mm/s^2 reads 1000x"),
                         (["foup_xy", "--reference-acc", str(mm), "--no-condition"], "mm/s^2 reads 1000x"),
                         (["foup_x", "--reference-acc", str(ms)], "a step of 2 reads like milliseconds")):
        proc = run_cli(capfd, "ilc", *args, "--out", str(tmp_path / "o"))
        assert proc.returncode == 2 and needle in proc.stderr and len(proc.stderr.strip().splitlines()) == 1
        assert not (tmp_path / "o").exists()


def test_a_lead_in_shorter_than_the_rest_window_is_refused(tmp_path):
    """The current is brought to rest over sysid.ilc.REST_S at both ends of the run: a lead-in or run-out shorter
    than that would taper the record itself, and is refused before any simulation; the twin's own are longer."""
    t, acc = oht_reference(0, duration_s=2.0, axes="x")
    p = tmp_path / "ref.csv"
    p.write_text(reference_csv_text(t, acc))
    assert min(LEAD_S, TAIL_S) >= REST_S
    with pytest.raises(InputError, match="brought to rest over"):
        prepare_ilc("hand_unit_x", p, lead_s=0.1)
    assert prepare_ilc("hand_unit_x", p, method="displacement", lead_s=0.1).lead_s == 0.1  # no rest window there


def test_an_ilc_whose_iterations_never_improved_says_so_with_the_hand_unit_the_record_asks_for():
    """Measured on a user's 2 mm record (foup_xy): 0.35 -> 0.44 -> ... -> 0.87 m/s^2, iteration 0 kept, and the
    summary read "0.35 -> 0.35" with no word of why; the line names the growth and the record's hand unit."""
    report = {"method": "acceleration", "iterations": 4, "best_iteration": 0, "lowest_error_iteration": 0,
              "rms_error_mps2": [0.35, 0.44, 0.69, 0.87, 0.35],
              "record_displacement_peak_m": {"x": 1.795e-3, "y": 1.2e-3},
              "open_loop_replay": {"x": {"hand_unit_peak_m": 1.3e-3}, "y": {"hand_unit_peak_m": 0.9e-3}}}
    line = no_progress_warning(report)
    assert line.startswith("warning: no iteration improved on the first (the error grew to 0.87 m/s^2)")
    assert "hand unit to 1795 um" in line
    assert no_progress_warning({**report, "best_iteration": 2, "lowest_error_iteration": 2}) is None
    # iteration 0 kept for the replay targets while a later one had the lower error: the learning did improve
    assert no_progress_warning({**report, "lowest_error_iteration": 3, "kept_for_targets": True}) is None
    assert no_progress_warning({**report, "iterations": 1, "rms_error_mps2": [0.35, 0.35]}) is None
    # no measured displacement (a record conditioning could not read): what the replay reached
    assert "hand unit to 1300 um" in no_progress_warning({**report, "record_displacement_peak_m": None})


@pytest.mark.slow
def test_with_the_friction_on_the_ilc_goes_back_to_its_best_with_half_the_step_and_goes_on_lowering_the_error(
        tmp_path):
    """Broadband seed 1 (2 s of it) on hand_unit_x, where the stick-slip weighs most. The full step's error rises
    after iteration 3 (measured 0.01135 -> 0.01185 -> 0.01386 m/s^2; full steps from there went on rising to 0.039
    at the tenth). Back at iteration 3 with half the step, the error goes on falling to 0.00841 at iteration 9
    (0.74x), and the open-loop replay's NRMSE (1-30 Hz) is 0.022 (0.052 with iteration 3 kept)."""
    t, acc = oht_reference(1, kind="broadband", axes="x", duration_s=2.0)
    path = tmp_path / "ref.csv"
    path.write_text(reference_csv_text(t, acc))
    setup = prepare_ilc("hand_unit_x", path, condition=False)
    run = run_ilc(setup, progress=False)
    res = run["result"]
    err = res.rms_error[:-1]  # the learning iterations (the last entry is the open-loop check)
    rise = next(k for k in range(1, len(err)) if err[k] >= min(err[:k]))
    assert err[rise + 1] >= min(err[:rise])  # two in a row: then the step is halved
    assert err[rise + 2] < min(err[:rise])  # the half step from the best improves on it (measured 0.00964)
    assert res.extra["final_learning_gain"] == pytest.approx(res.extra["learning_gain"] / 2)
    assert not res.extra["stopped_early"] and len(res.rms_error) == setup.iterations + 1
    best = res.extra["lowest_error_iteration"]
    assert best > rise + 1 and err[best] == min(err)
    assert err[best] <= 0.85 * min(err[:rise])
    assert run["metrics"]["x"]["nrmse_1_30hz"] <= 0.04
    assert abs(run["metrics"]["x"]["peak_error"]) <= 0.01


def test_the_ilc_summary_says_why_it_kept_an_iteration_other_than_its_lowest_error_one():
    assert _kept({"kept_for_targets": False, "best_iteration": 9, "lowest_error_iteration": 9}) == ""
    assert _kept({"method": "displacement"}) == ""
    assert _kept({"kept_for_targets": True, "best_iteration": 7, "lowest_error_iteration": 9}) == \
        ", the lowest-error one whose replay meets the targets; iteration 9's missed them"


def test_the_ilc_summary_says_how_far_its_step_was_halved():
    """The summary line of ``oht-twin ilc`` names the smaller step it went on with, or the smallest it tried."""
    report = {"learning_gain": 0.8, "final_learning_gain": 0.8, "stopped_early": False}
    assert _backtracked(report) == ""
    assert _backtracked({**report, "final_learning_gain": 0.2}) == \
        "; step halved to gain 0.2 after iterations that did not improve"
    assert _backtracked({**report, "final_learning_gain": 0.025, "stopped_early": True}) == \
        "; stopped: no step down to gain 0.05 improved on it"
    assert _backtracked({"method": "displacement"}) == ""


def test_the_measured_response_is_the_linear_plants_own():
    """:func:`sysid.ilc.measured_response` of eq 3.14 driven by 20 s of white current: within 5.3 % RMS of the
    TF's own response over 3-40 Hz (measured; held at 0.1: Welch's 1 Hz resolution smears the sharp pairs)."""
    plant = _acc_plant()
    u = np.random.default_rng(0).normal(size=(20000, 1)) * 0.3
    y = run_open_loop(plant, u, ["disturbance_x"], ["hand_unit_acc_x"])
    f = np.linspace(3.0, 40.0, 200)
    h, g = measured_response(u, y, plant.dt, f)[:, 0, 0], THESIS_TFS["3.14"].response(f)
    assert np.sqrt(np.mean(np.abs(h - g) ** 2)) / np.sqrt(np.mean(np.abs(g) ** 2)) < 0.1


def test_a_model_update_learns_where_the_model_is_80_degrees_off():
    """A model 80 degrees off the plant: the plain ILC does not converge (measured 1.4195 -> 1.4184 m/s^2 in 8
    iterations); replaced in 2-40 Hz by the response measured after iteration 2, the error falls to 0.138 (10 % of
    the first), and the result says when the model was updated. A check that refuses the update's run (called once,
    with its applied current) leaves the plain ILC's result, with the check's reason."""
    t, acc = oht_reference(5, duration_s=3.0, axes="x")
    tf = THESIS_TFS["3.14"]

    def model(f):
        return (tf.response(f) * np.exp(-1j * np.radians(80.0)))[:, None, None]

    def learn(at, check=None):
        return acceleration_ilc(_acc_plant(), acc, inputs=["disturbance_x"], outputs=["hand_unit_acc_x"],
                                model_frf=model, iterations=8, progress=False, rest_s=0.0, model_update_at=at,
                                model_update_check=check)

    plain, updated = learn(None), learn(2)
    assert plain.rms_error[-1] > 0.9 * plain.rms_error[0]
    assert updated.rms_error[:3] == plain.rms_error[:3]  # the same iterations until the update
    assert updated.rms_error[-1] < 0.2 * updated.rms_error[0] and updated.extra["model_update_iteration"] == 2
    assert updated.extra["model_update_skipped"] is None
    # a check that refuses the run keeps the model: the plain ILC's iterations, and the reason in the result
    seen = []
    kept = learn(2, lambda current: seen.append(current.shape) or "outside the model's range")
    assert kept.rms_error == plain.rms_error and np.array_equal(kept.current_a, plain.current_a)
    assert seen == [(len(acc), 1)] and kept.extra["model_update_iteration"] is None
    assert kept.extra["model_update_skipped"] == "outside the model's range"
    with pytest.raises(InputError, match="model update after iteration 8"):
        learn(8)


def test_the_measured_response_of_two_inputs_is_the_2x2_plant():
    """Two independent white currents through four FIR paths (each output a mix of both inputs): the H1 estimate
    maps U to Y with the right axes: 1.2e-4 of the largest |G| off (measured; held at 3e-4), where the transposed
    estimate would be 0.51 off."""
    rng = np.random.default_rng(1)
    u = rng.normal(size=(200000, 2))
    taps = {(0, 0): [1.0, 0.5], (0, 1): [0.3, -0.2, 0.1], (1, 0): [-0.4, 0.0, 0.2], (1, 1): [0.8, 0.3]}
    y = np.column_stack([sum(signal.lfilter(taps[i, j], [1.0], u[:, j]) for j in range(2)) for i in range(2)])
    dt = 1e-3
    f = np.linspace(5.0, 200.0, 50)
    g = np.zeros((len(f), 2, 2), complex)
    for (i, j), b in taps.items():
        g[:, i, j] = signal.freqz(b, [1.0], worN=f, fs=1.0 / dt)[1]
    h = measured_response(u, y, dt, f)
    assert np.max(np.abs(h - g)) < 3e-4 * np.max(np.abs(g))


def test_the_measured_coherence_is_the_share_of_each_outputs_power_the_inputs_explain():
    """Two white currents; output 0 a noiseless mix of both (coherence 1), output 1 one current through a gain of 0.8
    plus unit white noise: 0.64 / 1.64 = 0.390 of its power explained. Measured over 10-400 Hz (Welch segments of
    1024 samples): output 0 at least 0.999993 (held at 0.9999; the FIR's one-sample memory leaks across segments),
    output 1 median 0.384, every bin within 0.088 of 0.390 (held at 0.02 and 0.15)."""
    rng = np.random.default_rng(0)
    u = rng.normal(size=(100000, 2))
    y = np.column_stack([signal.lfilter([1.0, 0.5], [1.0], u[:, 0]) + 0.3 * u[:, 1],
                         0.8 * u[:, 1] + rng.normal(size=len(u))])
    c = measured_coherence(u, y, 1e-3, np.linspace(10.0, 400.0, 40))
    assert c.shape == (40, 2) and np.all(c[:, 0] > 0.9999)
    assert abs(np.median(c[:, 1]) - 0.64 / 1.64) < 0.02 and np.all(np.abs(c[:, 1] - 0.64 / 1.64) < 0.15)


def test_a_model_update_is_refused_before_work_where_it_cannot_run(tmp_path, capfd):
    """The displacement method has no model to update; the update after iteration 3 needs more iterations."""
    t = np.arange(0, 1.5, 1e-3)
    ref = tmp_path / "ref.csv"
    ref.write_text(reference_csv_text(t, (0.3 * np.sin(2 * np.pi * 8 * t) * np.hanning(len(t)))[:, None]))
    for extra, needle in ((["--method", "displacement"], "no model to update"), (["--iterations", "3"], "more than 3")):
        proc = run_cli(capfd, "ilc", "hand_unit_x", "--reference-acc", ref, "--model-update", *extra, "--out",
                       tmp_path / "never")
        assert proc.returncode == 2 and needle in proc.stderr and not (tmp_path / "never").exists()


@pytest.mark.slow
def test_with_a_model_update_the_ilc_replays_broadband_seed_4_within_0_04_with_the_friction_on(tmp_path, capfd):
    """``oht-twin ilc --model-update`` on the broadband kind's seed 4 (the reference whose lowest-error iteration the
    plain ILC misses with on every scene, as a scenario learns it): NRMSE (1-30 Hz) 0.020 against the plain ILC's
    0.058 on hand_unit_x (measured with `reference`'s 1 kHz CSV; held at 0.04); ilc.json and the summary say when
    the model was updated."""
    proc = run_cli(capfd, "reference", "--kind", "broadband", "--seed", 4, "--axes", "x", "--out", tmp_path / "r")
    assert proc.returncode == 0, proc.stderr
    ref = tmp_path / "r" / "reference_acc.csv"
    proc = run_cli(capfd, "ilc", "hand_unit_x", "--reference-acc", ref, "--model-update", "--quiet", "--out", tmp_path / "o")
    assert proc.returncode == 0, proc.stderr
    report = read_result(tmp_path / "o" / "ilc.json")
    assert report["model_update_iteration"] == 3 and "model: the twin measured after iteration 3" in proc.stdout
    assert report["open_loop_replay"]["x"]["nrmse_1_30hz"] < 0.04 and report["replay_targets"]["met"]


def test_a_missed_replay_hints_at_the_model_update_only_where_it_can_help():
    """The hint goes with a replay that misses its targets while the current stays off its limit and the FOUP off
    its clamp ends; a met replay, a saturated current (the record asks more than the coil gives) and a FOUP on its
    clamp ends (where the update keeps the linearization) get none, and so does a record asking almost no motion
    (a record in g: its unit is the thing to check)."""
    def check(met=False, saturation=0.0, travel_m=0.5e-3, asked_m=300e-6):
        return {"replay_targets": {"met": met}, "saturation_fraction": saturation,
                "open_loop_replay": {"x": {"clamp_travel_peak_m": travel_m, "clamp_gap_m": 0.93e-3}},
                "record_displacement_peak_m": {"x": asked_m}}

    hint = model_update_hint(check(), "--model-update")
    assert hint.startswith("hint: --model-update learns on the twin's measured response after iteration 3")
    assert model_update_hint(check(), "--ilc-model-update").startswith("hint: --ilc-model-update ")
    assert model_update_hint(check(met=True), "--model-update") is None
    assert model_update_hint(check(saturation=0.2), "--model-update") is None
    assert model_update_hint(check(travel_m=1.0e-3), "--model-update") is None
    assert model_update_hint(check(asked_m=31e-6), "--model-update") is None
    # a run of too few iterations for the update to come in is told that first
    few = model_update_hint({**check(), "iterations": 1}, "--model-update")
    assert few.startswith("hint: 1 learning iteration may be too few (--iterations; 10 by default")


def test_a_replay_whose_hand_unit_misses_the_records_displacement_is_named():
    """A replay whose hand-unit peak is more than 10 % off the displacement peak the record asks for on some axis
    (measured as conditioning does, under --no-condition too) gets a warning naming the axis with both peaks; within
    10 %, or without a measured displacement (a generated reference), none."""
    def check(peak_x_m, peak_y_m, conditioned=True):
        return {"open_loop_replay": {"x": {"hand_unit_peak_m": peak_x_m}, "y": {"hand_unit_peak_m": peak_y_m}},
                "record_displacement_peak_m": {"x": 363e-6, "y": 223e-6} if conditioned else None}

    line = displacement_warning(check(328e-6, 195e-6))
    assert line.startswith("warning: the replay's hand-unit displacement peak is off the record's (y: 195 um "
                           "against 223 um (-13 %))")
    assert "x:" not in line  # 328 / 363: -9.6 %, within
    assert displacement_warning(check(350e-6, 215e-6)) is None
    assert displacement_warning(check(100e-6, 100e-6, conditioned=False)) is None
    # learnt by the displacement ILC, the reason is that method's
    line = displacement_warning({**check(328e-6, 195e-6), "method": "displacement"})
    assert "low-passes what it learns above its critical frequency" in line and "learnt in band" not in line


def test_a_record_that_asks_little_motion_is_named_with_its_unit_in_question():
    """A record asking the hand unit for less than 150 um on every axis (a record in g asks 9.81x less than its
    motion: the thesis' open loop of 450-870 um reads 46-89 um, a new user's 1 mm record 102 um) gets a warning
    naming its largest axis, the unit and what it would ask in g, and under 50 um that the stick-slip shapes so
    small a motion; 150 um or more on some axis, or no measured displacement (a generated reference), none. Under
    50 um the model-update hint is left out (the unit first), above it kept beside the question."""
    def check(*peaks_m):
        return {"record_displacement_peak_m": dict(zip("xy", peaks_m))}

    line = small_record_warning(check(20e-6, 33e-6))
    assert line.startswith("warning: the record asks the hand unit for 33 um at most (y;")
    assert "stick-slip" in line and line.endswith("a record in g reads 9.81x smaller (in g, this one would ask 324 um)")
    line = small_record_warning(check(102e-6, 47e-6))
    assert line.startswith("warning: the record asks the hand unit for 102 um at most (x; the testbed's open loop "
                           "peaks near 800 um): is acc_x_mps2 in m/s^2?")
    assert "stick-slip" not in line and line.endswith("(in g, this one would ask 1000 um)")
    assert small_record_warning(check(20e-6, 160e-6)) is None
    assert small_record_warning({"record_displacement_peak_m": None}) is None
    missed = {"replay_targets": {"met": False}, "saturation_fraction": 0.0,
              "open_loop_replay": {"x": {"clamp_travel_peak_m": 0.1e-3, "clamp_gap_m": 0.93e-3}}}
    assert model_update_hint({**missed, **check(102e-6, 47e-6)}, "--model-update") is not None
    assert model_update_hint({**missed, **check(40e-6, 30e-6)}, "--model-update") is None


def test_an_axis_that_asks_almost_no_motion_beside_a_moving_one_is_named_where_its_replay_misses():
    """A record with X moving and Y a channel of sensor noise alone (ring 1's X with 0.01 m/s^2 RMS white noise on
    Y, learnt on foup_xy with friction, one run: Y asks 6 um, replays 58 um at NRMSE 1.08) gets a warning naming
    the quiet axis, both displacements and the remedy. An axis under 50 um whose replay meets its targets, or no
    axis under 50 um, gets none; every axis under 50 um is the small record's warning, not this one."""
    def check(x_m, y_m, missed=("y",)):
        return {"record_displacement_peak_m": {"x": x_m, "y": y_m},
                "replay_targets": {"missed": {a: {"nrmse_1_30hz": 1.08} for a in missed}},
                "open_loop_replay": {"x": {"hand_unit_peak_m": 1185e-6}, "y": {"hand_unit_peak_m": 58e-6}}}

    line = quiet_axis_warning(check(1297e-6, 6e-6))
    assert line.startswith("warning: the record asks almost no motion on y (y: 6 um asked, 58 um replayed) beside "
                           "1297 um on x:")
    assert line.endswith("a record of x alone (columns time_s,acc_x_mps2) plays x only")
    assert "cannot be played" in quiet_axis_warning({**check(6e-6, 1297e-6, missed=("x",))})
    assert quiet_axis_warning(check(1297e-6, 6e-6, missed=())) is None
    assert quiet_axis_warning(check(1297e-6, 60e-6)) is None
    assert quiet_axis_warning(check(20e-6, 6e-6)) is None and small_record_warning(check(20e-6, 6e-6)) is not None


def test_a_record_learnt_as_it_is_still_has_its_displacement_measured(tmp_path):
    """Under ``--no-condition`` the record is learnt as given, but the displacement it asks of the hand unit is
    measured as conditioning measures it (the same numbers: its peak and where its power sits), so that a record
    in g is still named and a scenario still says where its motion sits."""
    t = np.arange(3000) / 1000.0
    acc = 0.3 * np.sin(2 * np.pi * 6.0 * t) * np.sin(np.pi * t / 3.0) ** 2  # ~200 um of hand unit at 6 Hz
    path = tmp_path / "record_in_g.csv"
    path.write_text("time_s,acc_x_mps2\n" + "".join(f"{a:g},{b:.9g}\n" for a, b in zip(t, acc / 9.81)))
    conditioned = prepare_ilc("hand_unit_x", path)
    kept = conditioned.record_displacement_peak_m
    raw = prepare_ilc("hand_unit_x", path, condition=False)
    assert raw.conditioning is None and raw.record_displacement_peak_m == kept
    report = conditioned.conditioning
    assert raw.record_displacement_band_shares == {"bands_hz": report["displacement_bands_hz"],
                                                   "axes": {"x": report["axes"]["x"]["displacement_band_shares"]}}
    assert raw.record_displacement_band_shares["axes"]["x"][2] > 0.9  # its 6 Hz at 5-15 Hz
    assert kept["x"] == pytest.approx(0.3 / 9.81 / (2 * np.pi * 6.0) ** 2, rel=0.1)
    assert small_record_warning({"record_displacement_peak_m": raw.record_displacement_peak_m}) is not None


def test_a_record_learnt_as_it_is_that_drifts_away_is_named_with_the_remedy(tmp_path):
    """Under ``--no-condition`` a record keeps its offset: 0.2 m/s^2 over 3 s is a 0.9 m drift of its double
    integral, which no testbed plays from rest; the warning names the offset, the drift and the remedy. The same
    record conditioned, or a record with no offset learnt as it is, gets none."""
    t = np.arange(3000) / 1000.0
    acc = 0.3 * np.sin(2 * np.pi * 6.0 * t) * np.sin(np.pi * t / 3.0) ** 2
    path, clean = tmp_path / "offset.csv", tmp_path / "clean.csv"
    path.write_text("time_s,acc_x_mps2\n" + "".join(f"{a:g},{b + 0.2:.9g}\n" for a, b in zip(t, acc)))
    clean.write_text("time_s,acc_x_mps2\n" + "".join(f"{a:g},{b:.9g}\n" for a, b in zip(t, acc)))
    raw = prepare_ilc("hand_unit_x", path, condition=False)
    line = unconditioned_warning({"kept_drift": raw.kept_drift})
    assert line.startswith("warning: learnt as it is (--no-condition), the record drifts (x: offset +0.2 m/s^2, its "
                           "double integral +899 mm at the end)")  # 0.2 * 2.999^2 / 2, and the sine's own
    assert line.endswith("without --no-condition its offset, trend and drift are removed")
    # beside that warning the record's high-passed displacement is no yardstick for the replay's hand unit: the
    # replay line says what its figure leaves out, and no second warning gives the in-band reason
    replay = {"kept_drift": raw.kept_drift, "record_displacement_peak_m": {"x": 200e-6},
              "open_loop_replay": {"x": {"nrmse_1_30hz": 0.05, "peak_error": 0.01, "hand_unit_peak_m": 5e-3,
                                         "current_peak_a": 10.0}}}
    assert displacement_warning(replay) is None
    assert "hand unit 5000 um (record 200 um without its drift)" in replay_axis_line("x", replay)
    assert prepare_ilc("hand_unit_x", path).kept_drift is None
    assert unconditioned_warning({"kept_drift": prepare_ilc("hand_unit_x", clean, condition=False).kept_drift}) is None
    assert unconditioned_warning({"kept_drift": None}) is None


def test_a_replay_that_moves_the_hand_unit_hard_outside_the_record_is_named():
    """Outside the record (lead-in and run-out) a hand-unit acceleration above a quarter of the record's peak is
    named per axis with its share, and why for each method; below it, or on an axis the record leaves still, none."""
    def check(x_mps2, y_mps2):
        return {"open_loop_replay": {"x": {"lead_and_tail_acc_peak_mps2": x_mps2, "reference_peak_mps2": 0.285},
                                     "y": {"lead_and_tail_acc_peak_mps2": y_mps2, "reference_peak_mps2": 0.162}}}

    line = run_out_warning(check(0.05, 0.146))
    assert line.startswith("warning: outside the record the learnt current still moves the hand unit (y: 0.146 "
                           "m/s^2, 90 % of the record's peak)")
    assert "brought to rest over its first and last 200 ms" in line
    assert "not brought to rest" in run_out_warning({**check(0.05, 0.146), "method": "displacement"})
    assert run_out_warning(check(0.05, 0.03)) is None
    still = check(0.05, 0.03)
    still["open_loop_replay"]["y"]["reference_peak_mps2"] = 0.0  # an axis the record leaves still
    assert run_out_warning(still) is None
