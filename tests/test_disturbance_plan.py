"""twin.disturbance.plan_disturbance: a profile that leaves a scene's later axes out drives them with no
current; one with more axes than the scene drives is refused before any work."""
import json

import numpy as np
import pytest

from conftest import read_result, run_cli
from sysid.conditioning import condition_reference
from sysid.csvio import current_csv_text, read_reference_csv, reference_csv_text
from twin import disturbance, harness, learn_disturbance
from twin.errors import InputError
from twin.io import time_label


def _current(tmp_path, columns: int):
    t = np.arange(15000) * 1e-4
    cur = 0.5 * np.sin(2 * np.pi * 6 * t)
    path = tmp_path / f"current_{columns}.csv"
    path.write_text(current_csv_text(t, np.column_stack([cur] * columns)))
    return path, cur


def test_an_x_only_current_on_a_two_axis_scene_leaves_the_y_coil_idle(tmp_path):
    path, cur = _current(tmp_path, 1)
    d = disturbance.plan_disturbance("foup_xy", current_csv=path).realize()
    assert d.axes == "xy" and d.current_a.shape == (len(cur), 2)
    np.testing.assert_allclose(d.current_a[:, 0], cur, rtol=1e-8, atol=1e-12)  # the CSV keeps 9 digits
    assert not d.current_a[:, 1].any() and d.source.endswith("(X only; the Y actuation VCA idle)")


def test_an_x_only_record_on_a_two_axis_scene_is_learnt_on_x_and_leaves_the_y_coil_idle(tmp_path, monkeypatch):
    t = np.arange(0, 1.5, 1e-3)
    path = tmp_path / "x_only.csv"
    path.write_text(reference_csv_text(t, (0.3 * np.sin(2 * np.pi * 8 * t) * np.hanning(len(t)))[:, None]))
    plan = disturbance.plan_disturbance("foup_xy", reference_csv=path)
    assert plan.ilc_setup.axes == "x" and "Y actuation VCA idle" in plan.source
    learnt = np.random.default_rng(0).normal(size=(len(plan.ilc_setup.t), 1))  # what the ILC learns on X
    monkeypatch.setattr(disturbance, "learnt_current", lambda setup, progress=False: (learnt, None))
    d = plan.realize()
    assert d.current_a.shape == (len(learnt), 2) and not d.current_a[:, 1].any()
    np.testing.assert_array_equal(d.current_a[:, :1], learnt)


def test_a_two_axis_current_on_a_one_axis_scene_is_refused(tmp_path):
    path, _ = _current(tmp_path, 2)
    with pytest.raises(InputError, match=r"has columns for axes 'xy', the scene drives 'x': give it the X column "
                                         r"alone \(time_s,current_x_A\), or use a two-axis scene \(foup_xy\)"):
        disturbance.plan_disturbance("foup_x", current_csv=path)


def test_a_current_its_coil_cannot_carry_is_refused_and_one_in_ma_is_named(tmp_path):
    """The actuation VCAs take -10 to 10 A (models/common.xml): a current past that would be clipped and
    play another disturbance than the file's. A learnt current written at the limit passes."""
    t = np.arange(15000) * 1e-4
    for peak, needle in ((10.5, r"current_x_A reaches -?10\.5 A, beyond the X actuation VCA's -10 to 10 A \(its "
                                r"coil cannot carry it; played, it would be clipped\)$"),
                         (10.0001, r"reaches -?10 A, beyond"),
                         (800.0, r"reaches -?800 A, .* in mA\? divide it by 1000"),
                         (2560.0, r"reaches -?2560 A, .* in mA\? divide it by 1000")):
        path = tmp_path / f"current_{peak:g}.csv"
        path.write_text(current_csv_text(t, (peak * np.sin(2 * np.pi * 6 * t))[:, None]))
        with pytest.raises(InputError, match=needle):
            disturbance.plan_disturbance("foup_xy", current_csv=path)
    path.write_text(current_csv_text(t, np.clip(12.0 * np.sin(2 * np.pi * 6 * t), -10.0, 10.0)[:, None]))
    assert disturbance.plan_disturbance("foup_xy", current_csv=path).played is not None


def _record(tmp_path, name: str, peak_mps2: float):
    """1.5 s of an 8 Hz burst at the hand unit, ``peak_mps2`` at its peak."""
    t = np.arange(0, 1.5, 1e-3)
    path = tmp_path / name
    path.write_text(reference_csv_text(t, (peak_mps2 * np.sin(2 * np.pi * 8 * t) * np.hanning(len(t)))[:, None]))
    return path


@pytest.fixture
def no_cache(tmp_path, monkeypatch):
    monkeypatch.setenv("OHT_TWIN_CACHE", "off")


@pytest.mark.slow
def test_a_users_record_is_checked_open_loop_and_a_record_the_coil_cannot_give_is_named(tmp_path, no_cache, capfd):
    """A 0.5 m/s^2 burst is reproduced (the replay's targets met, the current never at its limit); a 100 m/s^2
    one (40 mm of hand unit; measured 29 % of samples at the limit) asks more than the 10 A actuation VCA gives:
    `run` says so in one line and keeps the check beside its results, as `oht-twin ilc` does."""
    ok = disturbance.plan_disturbance("hand_unit_x", reference_csv=_record(tmp_path, "ok.csv", 0.5)).realize()
    assert ok.replay["replay_targets"]["met"] and ok.replay["saturation_fraction"] == 0.0
    # the record starts after the learnt current's lead-in, which the figures' time axis says; a played current at 0
    assert ok.record_start_s == pytest.approx(0.25) and ok.t[0] == 0.0
    assert time_label(ok.record_start_s) == "time [s] (the reference from 0.25 s)"
    assert time_label(0.0) == "time [s]"
    assert disturbance.plan_disturbance("hand_unit_x", current_csv=_current(tmp_path, 1)[0]).realize().record_start_s == 0
    assert ok.replay["conditioning"]["highpass_hz"] == 1.0
    huge = _record(tmp_path, "huge.csv", 100.0)
    r = run_cli(capfd, "run", "pid_simulation", "--reference-acc", huge, "--duration", "1", "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    # the runs play the first second of the learnt current (0.25 s of rest, the record, 0.25 s of run-out), the
    # replay check is of all of it: both said
    assert "  the runs play its first 1 s of 2 s (--duration); the replay is of all of it" in r.stdout
    ran = json.loads((tmp_path / "o" / "results.json").read_text())
    assert ran["disturbance"] == f"ILC of {huge} (its first 1 s of 2 s: --duration)"
    warning = [ln for ln in r.stdout.splitlines() if ln.startswith("warning: the twin does not reproduce")]
    assert len(warning) == 1 and "x: NRMSE 1-30 Hz" in warning[0] and "the record asks more" in warning[0]
    assert "hint: --ilc-model-update" not in r.stdout  # no model helps a current at its limit
    check = json.loads((tmp_path / "o" / "disturbance.json").read_text())
    # the replay's numbers, as `oht-twin ilc` prints them, beside the hand unit the record asks for
    m, asked = check["open_loop_replay"]["x"], check["record_displacement_peak_m"]["x"]
    assert (f"the record's open-loop replay on the twin: x: NRMSE 1-30 Hz {m['nrmse_1_30hz']:.3f}, peak "
            f"{100 * m['peak_error']:+.1f} %, hand unit {1e6 * m['hand_unit_peak_m']:.0f} um (record "
            f"{1e6 * asked:.0f} um), current peak") in r.stdout
    assert not check["replay_targets"]["met"] and check["saturation_fraction"] > 0.2 and str(huge) in check["source"]


def test_an_output_path_that_is_a_file_is_refused_as_one(tmp_path, capfd):
    path, _ = _current(tmp_path, 1)
    taken = tmp_path / "taken"
    taken.write_text("a user's file\n")
    r = run_cli(capfd, "run", "pid_simulation", "--current", path, "--out", taken)
    assert r.returncode == 2 and r.stderr.strip().endswith("taken: is a file, not an output folder")
    assert taken.read_text() == "a user's file\n"


def test_a_scenario_conditions_a_record_as_asked_and_refuses_conditioning_without_one(tmp_path, capfd):
    record = _record(tmp_path, "r.csv", 0.5)
    plan = disturbance.plan_disturbance("hand_unit_x", reference_csv=record,
                                        conditioning={"highpass_hz": 2.0, "taper_s": 0.1})
    assert plan.ilc_setup.conditioning["highpass_hz"] == 2.0 and plan.ilc_setup.conditioning["taper_s"] == 0.1
    raw = disturbance.plan_disturbance("hand_unit_x", reference_csv=record, conditioning={"condition": False})
    assert raw.ilc_setup.conditioning is None
    path, _ = _current(tmp_path, 1)
    for argv, why in ((["--current", path, "--highpass-hz", "2"], "condition a --reference-acc record only"),
                      (["--reference-acc", record, "--no-condition", "--taper-s", "0.1"], "do not apply"),
                      (["--reference-acc", record, "--highpass-hz", "0"], "must be > 0"),
                      # a run too short to hold a period, or one that ends in the rest before the record
                      (["--current", path, "--duration", "1e-4"], "--duration 0.0001 s must be >= 0.1 s"),
                      (["--reference-acc", record, "--duration", "0.2"], "ends before the record begins")):
        r = run_cli(capfd, "run", "pid_simulation", *argv, "--out", tmp_path / "refused")
        assert r.returncode == 2 and why in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not (tmp_path / "refused").exists()


@pytest.mark.parametrize("fs_hz, start_s", [(1000.0, 1234.5), (2048.0, 0.0), (2048.0, 1234.5)])
def test_the_conditioned_record_is_written_from_zero_without_a_late_clocks_round_off(tmp_path, fs_hz, start_s):
    """A clock that starts at 1234.5 s leaves ~1e-13 s of round-off in each time from the start, which 15 written
    digits would show (0.000999999999976353); the conditioned CSV's times are the sample times from 0 as written,
    and a 2048 Hz period (0.00048828125, exact in binary) is kept to the bit."""
    k = np.arange(int(1.5 * fs_hz))
    path = tmp_path / "late.csv"
    path.write_text(reference_csv_text(start_s + k / fs_hz, (0.3 * np.sin(2 * np.pi * 8 * k / fs_hz))[:, None]))
    text = learn_disturbance.prepare_ilc("hand_unit_x", path).reference_files()["reference_conditioned.csv"]
    times = [line.split(",")[0] for line in text.splitlines()[1:4]]
    assert times == ["0", repr(1 / fs_hz), repr(2 / fs_hz)]


def test_the_raw_record_is_kept_at_its_own_times(tmp_path):
    """A record logged from t = 12.3 s: reference_raw.csv keeps its times, the conditioned one starts at 0."""
    t = 12.3 + np.arange(0, 1.5, 1e-3)
    acc = 0.3 * np.sin(2 * np.pi * 8 * t)[:, None]
    path = tmp_path / "late.csv"
    path.write_text(reference_csv_text(t, acc))
    files = learn_disturbance.prepare_ilc("hand_unit_x", path).reference_files()
    for name, first in (("reference_raw.csv", 12.3), ("reference_conditioned.csv", 0.0)):
        (tmp_path / name).write_text(files[name])
        back_t, back, _ = read_reference_csv(tmp_path / name)
        assert back_t[0] == pytest.approx(first, abs=1e-9) and len(back_t) == len(t)
    raw_t, raw, _ = read_reference_csv(tmp_path / "reference_raw.csv")
    np.testing.assert_allclose(raw_t, t, atol=1e-8)
    np.testing.assert_allclose(raw, acc, rtol=1e-8, atol=1e-12)


def test_an_output_folder_that_holds_an_earlier_runs_files_is_named_before_they_mix(tmp_path, capfd):
    path, _ = _current(tmp_path, 1)
    out = tmp_path / "out"
    out.mkdir()
    (out / "results.json").write_text("{}\n")
    r = run_cli(capfd, "run", "pid_simulation", "--current", path, "--duration", "0.5", "--out", out)
    assert r.returncode == 0, r.stderr
    assert f"note: {out} already holds 1 file (results.json); this run replaces those of the same name" in r.stdout


@pytest.mark.slow
def test_a_scenario_says_when_its_disturbance_drives_the_foup_onto_its_clamp_ends(tmp_path, capfd):
    """A played current whose open loop swings the FOUP through its clamp gap (3 A at the 3.7 Hz anti-resonance:
    1448 um of travel against the 930 um gap of foup_x, measured) gets one warning line and its travel kept in
    ``disturbance.json``."""
    t = np.arange(20000) * 1e-4
    path = tmp_path / "hard.csv"
    path.write_text(current_csv_text(t, (3.0 * np.sin(2 * np.pi * 3.7 * t))[:, None]))
    r = run_cli(capfd, "run", "foup_x_dobc", "--current", path, "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    lines = [ln for ln in r.stdout.splitlines() if "drives the FOUP onto its clamp ends" in ln]
    assert len(lines) == 1 and lines[0].startswith("warning: the disturbance drives") and "(x: travel " in lines[0]
    clamp = json.loads((tmp_path / "o" / "disturbance.json").read_text())["open_loop_clamp"]["x"]
    assert 1.4 * clamp["clamp_gap_m"] < clamp["clamp_travel_peak_m"] < 1.7 * clamp["clamp_gap_m"]
    # the runs log the clamp too: the open loop's travel is the check's (a separate rollout), to the bit, and each
    # run says how often the FOUP reached the ends (measured 55 open loop, 55 DOBC: bounces count; the loop has no
    # authority at 6 mm of hand unit)
    runs = read_result(tmp_path / "o" / "results.json")["foup_clamp"]
    assert runs["travel_peak_m"]["open_loop"]["x"] == clamp["clamp_travel_peak_m"]
    assert runs["gap_m"]["x"] == clamp["clamp_gap_m"] and runs["impacts"]["open_loop"] >= 15  # 7.4 cycles, 2 ends
    line = next(ln for ln in r.stdout.splitlines() if ln.startswith("FOUP clamp travel"))
    assert line.startswith(f"FOUP clamp travel (gap {1e6 * clamp['clamp_gap_m']:.0f} um): open loop "
                           f"{1e6 * clamp['clamp_travel_peak_m']:.0f} um, {runs['impacts']['open_loop']} impacts; DOBC")


def test_a_scenario_whose_record_the_ilc_missed_where_the_model_update_may_help_says_so(tmp_path, monkeypatch, capfd):
    """A user's record whose replay missed its targets with the current off its limit and the FOUP off its clamp
    ends: the scenario prints the warning and a hint naming --ilc-model-update; asked for the update, no hint. The
    learnt current and its check are stood in for (the wiring is what is tested; the hint's rule has its own test)."""
    _, cur = _current(tmp_path, 1)
    t = np.arange(len(cur)) * 1e-4
    missed = {"open_loop_replay": {"x": {"nrmse_1_30hz": 0.15, "peak_error": -0.02, "hand_unit_peak_m": 4e-4,
                                         "lead_and_tail_acc_peak_mps2": 0.01, "reference_peak_mps2": 0.5,
                                         "current_peak_a": 0.3}},
              "replay_targets": {"met": False, "nrmse_1_30hz_max": 0.1, "peak_error_max": 0.1,
                                 "missed": {"x": {"nrmse_1_30hz": 0.15}}},
              "saturation_fraction": 0.0, "conditioning": None}

    def realize(self, progress=False):
        return disturbance.Disturbance(t, cur[:, None], "x", "a record", None, missed)

    monkeypatch.setattr(disturbance.DisturbancePlan, "realize", realize)
    record = _record(tmp_path, "r.csv", 0.5)
    for extra, hinted in (((), True), (("--ilc-model-update",), False)):
        r = run_cli(capfd, "run", "pid_simulation", "--reference-acc", record, *extra, "--quiet",
                    "--out", tmp_path / f"o{len(extra)}")
        assert r.returncode == 0, r.stderr
        assert "warning: the twin does not reproduce the record" in r.stdout
        assert ("hint: --ilc-model-update learns on the twin's measured response" in r.stdout) == hinted


def test_a_foup_scenario_on_a_record_keeps_where_the_records_displacement_sits(tmp_path, monkeypatch, capfd):
    """A FOUP scenario on a user's record prints the conditioning line with the displacement's power per band and
    keeps the shares in ``results.json["record_displacement_band_shares"]`` (its 8 Hz burst: at 5-15 Hz); the
    learnt current is stood in for (the wiring is what is tested)."""
    record = _record(tmp_path, "r.csv", 0.5)
    t_rec, acc = read_reference_csv(record)[:2]
    report = condition_reference(t_rec, acc, axes="x").report()
    _, cur = _current(tmp_path, 1)
    t = np.arange(len(cur)) * 1e-4
    check = {"open_loop_replay": {"x": {"nrmse_1_30hz": 0.01, "peak_error": 0.0, "hand_unit_peak_m": 1e-4,
                                        "lead_and_tail_acc_peak_mps2": 0.0, "reference_peak_mps2": 0.5,
                                        "current_peak_a": 0.3}},
             "replay_targets": {"met": True}, "saturation_fraction": 0.0, "conditioning": report,
             "record_displacement_peak_m": {"x": report["axes"]["x"]["displacement_peak_m"]},
             "record_displacement_band_shares": {"bands_hz": report["displacement_bands_hz"],
                                                 "axes": {"x": report["axes"]["x"]["displacement_band_shares"]}}}

    def realize(self, progress=False):
        return disturbance.Disturbance(t, 0.2 * cur[:, None], "x", "a record", None, check)

    monkeypatch.setattr(disturbance.DisturbancePlan, "realize", realize)
    r = run_cli(capfd, "run", "foup_x_dobc", "--reference-acc", record, "--quiet", "--out", tmp_path / "o")
    assert r.returncode == 0, r.stderr
    assert "its power at 0-3/3-5/5-15/15-30/>30 Hz " in r.stdout
    # the thesis column beside a user's record is the testbed's on the thesis' own record, and says so
    assert "thesis recipe   thesis (on its own record)" in r.stdout
    res = read_result(tmp_path / "o" / "results.json")
    assert res["record_start_s"] == 0.0  # the stood-in current has no lead-in
    shares = res["record_displacement_band_shares"]
    assert shares["bands_hz"][2] == [5.0, 15.0] and shares["axes"]["x"][2] > 0.9
    assert shares["axes"]["x"] == pytest.approx(report["axes"]["x"]["displacement_band_shares"])
    assert isinstance(res["worse_than_open_loop"], list)
    assert all(f"{w}" in r.stdout for w in res["worse_than_open_loop"])  # the console names the same signals
    # the record's check keeps the warnings the console printed (here: the stood-in replay's 100 um against the
    # record's 199 um)
    printed = [line for line in r.stdout.splitlines() if line.startswith("warning:")]
    kept = read_result(tmp_path / "o" / "disturbance.json")["warnings"]
    assert kept == printed and len(kept) == 1 and "displacement peak is off the record's" in kept[0]


def test_every_seed_a_scenario_plans_is_of_the_kind_and_ilc_asked_for(tmp_path, capfd):
    """``--kind`` and ``--ilc-model-update`` reach every synthetic reference a scenario plans (a study's test and
    training seeds as well as its main one), which are named by kind beyond the default's (a filter trained on
    broadband seed 100 is not taken as trained on joint-rings seed 100); ``--kind`` with a played current or a
    record is refused before any work."""
    args = harness.scenario_parser("x", gains=False).parse_args(["--kind", "broadband", "--ilc-model-update"])
    harness.check_disturbance_options(args)
    plans = harness.seed_plans(args, "foup_xy", [12, 100])
    assert list(plans) == ["broadband seed 12", "broadband seed 100"]
    assert all(p.ilc_setup.model_update and "of kind broadband" in p.source for p in plans.values())
    default = harness.scenario_parser("x", gains=False).parse_args([])
    harness.check_disturbance_options(default)
    harness.check_disturbance_options(default)  # a second check (as a study's own and then the harness's) passes
    assert harness.reference_kind(default) == "joint-rings"
    assert list(harness.seed_plans(default, "foup_xy", [12])) == ["seed 12"]
    assert not harness.seed_plans(default, "foup_xy", [12])["seed 12"].ilc_setup.model_update
    path, _ = _current(tmp_path, 1)
    for scenario in ("foup_xy_dobc", "judge_shaped_dobc"):
        r = run_cli(capfd, "run", scenario, "--current", path, "--kind", "broadband", "--out", tmp_path / scenario)
        assert r.returncode == 2 and "--kind broadband is the kind of the synthetic references: not with --current" \
            in r.stderr and not (tmp_path / scenario).exists()
    r = run_cli(capfd, "run", "monte_carlo", "--current", path, "--kind", "broadband", "--out", tmp_path / "mc")
    assert r.returncode == 2 and "not with --current" in r.stderr and not (tmp_path / "mc").exists()
