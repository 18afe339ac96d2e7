"""The ILC on references the project did not write, every scene, checked without the project's code.

A user's record (:mod:`foreign_references`: rings at random times, band noise, a sensor offset, a window cut
out of a longer record) or a generated reference of each kind goes through ``oht-twin ilc`` as a user would
run it; the learnt current is then played on the plain scene file with MuJoCo alone (control VCAs at zero)
and compared with the conditioned reference the command wrote beside it.
"""

import mujoco
import numpy as np
import pytest
from scipy import signal

from conftest import SCENE_FILES, read_result, run_cli
from foreign_references import bump_record_csv, ring_reference_csv
from sysid.csvio import current_csv_text
from twin import disturbance


def _x_only(path, out):
    lines = path.read_text().splitlines()
    out.write_text("\n".join(",".join(line.split(",")[:2]) for line in lines) + "\n")
    return out


def _replay(scene_file, current_csv):
    """``current.csv`` on the plain scene from its ``home`` keyframe: times [s] (the record starts at 0) and the
    hand-unit accelerometer's driven components [m/s^2] relative to rest, one row per played sample."""
    cur = np.loadtxt(current_csv, delimiter=",", skiprows=1, ndmin=2)
    model = mujoco.MjModel.from_xml_path(str(scene_file))
    # the bearing friction on, as `oht-twin ilc` learns the current and the scenarios play it
    model.opt.disableflags &= ~int(mujoco.mjtDisableBit.mjDSBL_FRICTIONLOSS)
    data = mujoco.MjData(model)
    mujoco.mj_resetDataKeyframe(model, data, model.key("home").id)
    axes = "xy"[:cur.shape[1] - 1]
    acts = [model.actuator(f"disturbance_{a}").id for a in axes]
    adr = model.sensor_adr[model.sensor("hand_unit_acc").id]
    mujoco.mj_forward(model, data)
    rest = data.sensordata[adr:adr + len(axes)].copy()
    out = np.empty((len(cur), len(axes)))
    for k in range(len(cur)):
        data.ctrl[acts] = cur[k, 1:]
        mujoco.mj_step(model, data)
        out[k] = data.sensordata[adr:adr + len(axes)] - rest
    return cur[:, 0], out, cur[:, 1:]


def _cases():
    out = []
    for scene in ("hand_unit_x", "foup_x", "foup_xy"):
        out += [(scene, "ring", 4, {"offset_mps2": 0.05}), (scene, "ring", 5, {"taper": False, "offset_mps2": 0.05})]
        out += [(scene, "broadband", {"hand_unit_x": 0, "foup_x": 1, "foup_xy": 2}[scene], {})]
    return out + [("foup_xy", "ring", 1, {}), ("foup_xy", "joint-rings", 3, {})]


@pytest.mark.parametrize("scene, kind, seed, kw", _cases())
@pytest.mark.slow
def test_learnt_current_replays_the_conditioned_reference(tmp_path, capfd, scene, kind, seed, kw):
    """Replayed on the scene file with its bearing friction on, as `ilc` learns it, within the record: NRMSE (1-30
    Hz) <= 0.1 and the largest peak within 10 % (the targets; measured on the ring and joint-rings cases: NRMSE
    <= 0.03). The broadband cases, whose small motion the stick-slip shapes most, meet them too (measured 0.054 /
    0.058-0.060 / 0.069 on foup_x / foup_xy / hand_unit_x, as the command's own replay in `ilc.json`); foup_x's
    peak sits at the peak target's edge: its lowest-error iteration's replay peaks -10.02 % and misses, the
    iteration kept (the lowest-error one that meets the targets) -9.99 %.
    The current starts and ends at rest (|i| <= 1 % of its peak at both ends: measured exactly 0, the rest
    window's)."""
    if kind == "ring":
        ref = ring_reference_csv(seed, tmp_path / "record.csv", **kw)
    else:
        proc = run_cli(capfd, "reference", "--kind", kind, "--seed", seed, "--out", tmp_path / "gen")
        assert proc.returncode == 0, proc.stderr
        ref = tmp_path / "gen" / "reference_acc.csv"
    if scene != "foup_xy":
        ref = _x_only(ref, tmp_path / "record_x.csv")
    out = tmp_path / "ilc"
    proc = run_cli(capfd, "ilc", scene, "--reference-acc", ref, "--quiet", "--out", out)
    assert proc.returncode == 0, proc.stderr
    report = read_result(out / "ilc.json")
    assert "conditioned: 1 Hz high-pass" in proc.stdout and report["conditioning"]["highpass_hz"] == 1.0
    assert ("does not reproduce the record" in proc.stdout) == (not report["replay_targets"]["met"])
    # ilc.json keeps every warning the console printed
    printed = [line.strip() for line in proc.stdout.splitlines() if line.strip().startswith("warning:")]
    assert report["warnings"] == printed
    assert report["replay_targets"]["met"]
    # an iteration other than the lowest-error one kept for the targets is said so (measured: foup_x broadband)
    assert ("the lowest-error one whose replay meets the targets" in proc.stdout) == report["kept_for_targets"]
    # a miss the model update may help with says so (the current off its limit, the FOUP off its clamp ends)
    helps = not (report["replay_targets"]["met"] or report["saturation_fraction"] > 0.01
                 or any(m.get("clamp_travel_peak_m", 0.0) >= m.get("clamp_gap_m", np.inf)
                        for m in report["open_loop_replay"].values()))
    assert ("hint: --model-update" in proc.stdout) == helps
    assert report["friction"] is True
    # the replay's hand unit beside what the record asks of it
    assert f"(record {1e6 * report['conditioning']['axes']['x']['displacement_peak_m']:.0f} um)" in proc.stdout
    if kw.get("offset_mps2"):
        assert report["conditioning"]["axes"]["x"]["offset_mps2"] == pytest.approx(kw["offset_mps2"], abs=0.01)
    t, acc, current = _replay(SCENE_FILES[scene], out / "current.csv")
    cond = np.loadtxt(out / "reference_conditioned.csv", delimiter=",", skiprows=1, ndmin=2)
    for i, (nrmse, peak) in enumerate(_against(t, acc, cond)):
        assert nrmse <= 0.1, (i, nrmse)
        assert abs(peak - 1.0) <= 0.1, (i, peak)
        assert max(abs(current[0, i]), abs(current[-1, i])) <= 0.01 * np.max(np.abs(current[:, i]))


def _against(t, acc, reference):
    """Per axis, the replay ``acc`` at times ``t`` [s] against ``reference`` (rows ``time_s, acc...``, the record
    from 0) over the record: NRMSE in the 1-30 Hz band of the error inside the record, and the ratio of the largest
    peaks. The error outside the record is left out before filtering: in the lead-in and run-out the current moves
    the plant while the record asks for rest (on the broadband kind 6x the record's own error, RMS), and the 1 Hz
    corner would smear that into the record's first and last second."""
    record = (t >= 0.0) & (t <= reference[-1, 0])
    sos = signal.butter(4, [1.0, 30.0], btype="bandpass", fs=1.0 / (t[1] - t[0]), output="sos")
    out = []
    for i in range(acc.shape[1]):
        wanted = np.where(record, np.interp(t, reference[:, 0], reference[:, 1 + i]), 0.0)
        err = signal.sosfiltfilt(sos, np.where(record, acc[:, i] - wanted, 0.0))[record]
        band = signal.sosfiltfilt(sos, wanted)[record]
        out.append((np.sqrt(np.mean(err ** 2)) / np.sqrt(np.mean(band ** 2)),
                    np.max(np.abs(acc[record, i])) / np.max(np.abs(wanted[record]))))
    return out


@pytest.mark.parametrize("scene", ["hand_unit_x", "foup_xy"])
@pytest.mark.slow
def test_the_current_a_scenario_plays_reproduces_its_synthetic_reference_with_the_friction_on(tmp_path, scene):
    """The seed-0 joint-rings reference every chapter-4 scenario plays by default, as the scenario learns it
    (:func:`twin.disturbance.plan_disturbance`), replayed on the scene file with its bearing friction on.
    Measured: NRMSE (1-30 Hz) 0.004 (hand_unit_x), 0.002 / 0.002 (foup_xy) and peaks within 0.06 %; a current
    learnt on the frictionless twin misses in the same replay by NRMSE 0.31 (hand_unit_x) and 0.22 / 0.24 (foup_xy),
    with peaks 6-16 % low."""
    plan = disturbance.plan_disturbance(scene, seed=0)
    d = plan.realize()
    (tmp_path / "current.csv").write_text(current_csv_text(plan.ilc_setup.record_time(), d.current_a))
    (tmp_path / "reference.csv").write_text(plan.reference_text)
    t, acc, _ = _replay(SCENE_FILES[scene], tmp_path / "current.csv")
    ref = np.loadtxt(tmp_path / "reference.csv", delimiter=",", skiprows=1, ndmin=2)
    for i, (nrmse, peak) in enumerate(_against(t, acc, ref)):
        assert nrmse <= 0.01, (i, nrmse)
        assert abs(peak - 1.0) <= 0.01, (i, peak)


@pytest.mark.slow
def test_with_a_model_update_a_record_that_drives_the_foup_onto_its_clamp_ends_keeps_the_linearization(tmp_path, capfd):
    """``oht-twin ilc foup_x --model-update`` on ring record 5 (untapered), whose current drives the FOUP onto its
    clamp ends by iteration 3 (1.09 mm of a 0.93 mm gap, measured): the response measured there is of an impacting
    plant, and learning on it took this replay from NRMSE 0.015 to 0.214 (measured, before the check). The ILC keeps
    its linearization, says why in ``ilc.json`` and on its summary line, and replays as the plain ILC does: 0.014 on
    the scene file (measured; the command's own replay 0.016; held at 0.03)."""
    ref = _x_only(ring_reference_csv(5, tmp_path / "record.csv", taper=False, offset_mps2=0.05), tmp_path / "x.csv")
    out = tmp_path / "ilc"
    proc = run_cli(capfd, "ilc", "foup_x", "--reference-acc", ref, "--model-update", "--quiet", "--out", out)
    assert proc.returncode == 0, proc.stderr
    report = read_result(out / "ilc.json")
    assert report["model_update_iteration"] is None
    assert report["model_update_skipped"].startswith("the FOUP on its clamp ends (x: travel ")
    assert f"model: the linearization kept, {report['model_update_skipped']}" in proc.stdout
    t, acc, _ = _replay(SCENE_FILES["foup_x"], out / "current.csv")
    cond = np.loadtxt(out / "reference_conditioned.csv", delimiter=",", skiprows=1, ndmin=2)
    (nrmse, peak), = _against(t, acc, cond)
    assert nrmse <= 0.03 and abs(peak - 1.0) <= 0.1


@pytest.mark.slow
def test_with_a_model_update_a_second_outside_record_replays_within_the_targets(tmp_path, capfd):
    """``oht-twin ilc foup_xy --model-update`` on the second outside hand's record (rail-joint bumps with velocity
    steps, 20-60 Hz noise, offsets, 1 kHz; FOUP off its clamp ends): the update weighted by each output's
    coherence with the currents replays it to NRMSE (1-30 Hz) 0.011 / 0.011 on the scene file (the command's own
    replay 0.011 / 0.011; plain ILC 0.057 / 0.061; the same update without the coherence weight 0.145 / 0.119, a
    miss, all measured); held at 0.03 and peaks within 10 %. The record ends with the hand unit off its rest: outside
    it (the lead-in and run-out, where the current is brought to rest over 0.2 s) the hand unit's acceleration peak
    is 3.3 / 6.3 % of the record's (measured; a 20 ms rest window let the plain ILC's Y reach 90 %); held at
    12 %."""
    ref = bump_record_csv(tmp_path / "record.csv")
    out = tmp_path / "ilc"
    proc = run_cli(capfd, "ilc", "foup_xy", "--reference-acc", ref, "--model-update", "--quiet", "--out", out)
    assert proc.returncode == 0, proc.stderr
    report = read_result(out / "ilc.json")
    assert report["model_update_iteration"] == 3 and report["replay_targets"]["met"]
    t, acc, _ = _replay(SCENE_FILES["foup_xy"], out / "current.csv")
    cond = np.loadtxt(out / "reference_conditioned.csv", delimiter=",", skiprows=1, ndmin=2)
    for i, (nrmse, peak) in enumerate(_against(t, acc, cond)):
        assert nrmse <= 0.03 and abs(peak - 1.0) <= 0.1, (i, nrmse, peak)
    outside = (t < cond[0, 0]) | (t > cond[-1, 0])
    assert outside.sum() > 0.45 / (t[1] - t[0])  # the 0.25 s lead-in and run-out are played
    for i in range(2):
        assert np.max(np.abs(acc[outside, i])) <= 0.12 * np.max(np.abs(cond[:, 1 + i])), i
