"""Chapter-4 scenarios through `oht-twin run`: the contract's results.json, recording and figures."""
import json
import re
import subprocess
from dataclasses import asdict, replace

import numpy as np
import pytest
from scipy import signal

from conftest import read_result, run_cli
from controllers.observer import discretize
from sysid.csvio import current_csv_text, read_current_csv
from sysid.reference import oht_reference
from twin import names
from twin.cli import rerun_executable
from twin.closed_loop import run
from twin.design.tuning import TWIN_TUNING
from twin.errors import DivergenceError
from twin.io import run_each
from twin.metrics import momentum_capacity_ns, peak_momentum, peak_ratios, worse_signals
from twin.scenes import load_model
from twin.sensors import quantize_array
from twin.studies import foup_dobc, testbed_pid_vs_dobc, tune_dobc
from twin.studies.do_phase_lag import lags, observer, q_filtered


def _run(capfd, *args):
    """``oht-twin run ARGS`` in this process (the console script's entry point, :func:`conftest.run_cli`)."""
    return run_cli(capfd, "run", *args)


@pytest.fixture(scope="module")
def short_current(tmp_path_factory):
    """A 2 s disturbance current (a smooth 6 Hz burst) so the scenarios skip the ILC."""
    t = np.arange(20000) * 1e-4
    cur = 0.8 * np.sin(2 * np.pi * 6 * t) * np.exp(-((t - 1.0) / 0.4) ** 2)
    path = tmp_path_factory.mktemp("cur") / "current.csv"
    path.write_text(current_csv_text(t, cur[:, None]))
    return path


@pytest.mark.slow
def test_pid_simulation_writes_contract_results_and_a_recording(tmp_path, short_current, capfd):
    r = _run(capfd, "pid_simulation", "--current", str(short_current), "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    res = read_result(tmp_path / "results.json")
    assert set(res["runs"]) == {"open_loop", "pid"} and res["partial"] is False
    m = res["metrics"]["hand_unit_x"]
    assert m["reduction"] == pytest.approx(1 - m["closed_loop_peak"] / m["open_loop_peak"])
    for key in ("moving_mass_stroke_peak_x", "end_stop_hits", "saturation_fraction"):
        assert key in res["metrics"]
    # Figure 4-3(c): 8 Hz is inside the inertial actuator's authority, the double PI cuts it
    case = res["cases"]["sine_8hz"]
    assert case["pid_peak_m"] < 0.5 * case["open_loop_peak_m"]
    assert (tmp_path / "recording.rrd").stat().st_size > 10000 and (tmp_path / "pid_simulation.png").exists()
    # the recording holds the profile's runs and, in a tab each, Figure 4-3's cases that results.json reports
    stats = subprocess.run([rerun_executable(), "rrd", "stats", str(tmp_path / "recording.rrd")], capture_output=True,
                           text=True)
    assert stats.returncode == 0, stats.stderr
    for case in res["cases"]:
        for run_name in ("open_loop", "pid"):
            assert f"/cases/{case}/hand_unit/x/{run_name}:" in stats.stdout, (case, run_name)


def test_the_lag_estimator_reads_a_known_delay_and_qs_phase_on_a_sine():
    """Eqs 4.4-4.6's peak-to-peak method (twin.studies.do_phase_lag.lags) on sines whose amplitude ramps up (the
    largest peaks last): an exact 4 ms delay reads as omega tau (measured within 0.24 deg), Q = 150^2/(s+150)^2
    alone as its phase lag, eq 4.5 (measured within 0.67 deg)."""
    t = np.arange(15000) * 1e-4
    for w in (100.0, 296.5, 432.3):
        x = (t / t[-1]) * np.sin(w * t)
        delayed = lags(t, x, (t / t[-1]) * np.sin(w * (t - 0.004)), n=1)[0]
        assert delayed["measured_lag_deg"] == pytest.approx(np.degrees(w * 0.004), abs=0.5)
        through_q = lags(t, x, q_filtered(x, 1e-4), n=1)[0]
        assert through_q["measured_lag_deg"] == pytest.approx(2 * np.degrees(np.arctan(w / 150.0)), abs=1.3)


def test_the_observer_lags_as_q_does_and_bearing_friction_adds_to_it(short_current):
    """The discrete observer on the encoder's view of hand_unit_x, on the 6 Hz burst: friction off, its lag is
    Q's read the same way on the actual force (measured 29.9 / 30.9 vs 28.5 / 28.1 deg, the lumped model's
    mismatch with the twin); friction on, the observer takes the bearing's Coulomb force for disturbance and lags
    more (measured 41.8 / 40.8 deg: +13 deg at this 0.8 A)."""
    t, cur, _ = read_current_csv(short_current)
    extra = {}
    for friction in (False, True):
        model = load_model("hand_unit_x", friction=friction)
        gear = float(model.actuator(names.disturbance("x")).gear[0])
        x = quantize_array(run(model, cur, None).hand_unit[:, 0], 1.25e-6)
        actual = gear * cur[:, 0]
        rows = lags(t, actual, signal.sosfilt(discretize(observer(model), 1e-4, "tustin").sos, x),
                    reference=q_filtered(actual, 1e-4))
        extra[friction] = [r["measured_lag_deg"] - r["q_filtered_lag_deg"] for r in rows]
    assert len(extra[False]) == 2 and all(0.0 < e < 6.0 for e in extra[False])
    assert len(extra[True]) == 2 and all(e > 8.0 for e in extra[True])


def test_on_a_ringing_transient_the_peak_method_strays_from_eq_4_6_with_q_alone():
    """No twin, no observer: the synthetic references' X acceleration (seeds 0-5, joint-rings) through Q alone,
    read by eqs 4.4-4.6 at the two largest peaks. The method, exact on a sine (the test above), strays from eq 4.5
    on these transients both ways: measured -10.3 to +23.7 deg. So a gap like do_phase_lag's on seed 0 (57.1 vs
    70.5 deg, Q alone 51.6) is the method's reading of a transient, not the observer's lag."""
    deviation = []
    for seed in range(6):
        t, acc = oht_reference(seed)
        x = acc[:, 0]
        for row in lags(t, x, q_filtered(x, float(t[1] - t[0])), n=2):
            deviation.append(row["measured_lag_deg"] - row["theoretical_lag_deg"])
    assert len(deviation) == 12
    assert min(deviation) < -5.0 and max(deviation) > 12.0  # measured -10.3 / +23.7
    assert max(abs(d) for d in deviation) < 40.0


@pytest.mark.slow
def test_do_phase_lag_follows_eqs_4_4_to_4_6(tmp_path, short_current, capfd):
    """On Table 4.1's frequencies as steady sines the twin's observer lags by eq 4.5 (measured 129.1 vs 126.3 deg
    at 296.5 rad/s, 134.1 vs 141.8 at 432.3: the encoder's 28 counts there). Every row read on the disturbance
    carries the same method's reading of Q alone on the actual force."""
    r = _run(capfd, "do_phase_lag", "--current", str(short_current), "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    res = read_result(tmp_path / "results.json")
    assert res["phase_lag"] and "metrics" not in res  # no controller ran: no reductions
    assert all(row["q_filtered_lag_deg"] is not None for row in res["phase_lag"])
    tolerance_deg = {296.5: 6.0, 432.3: 15.0}
    for sine in res["table_4_1_sines"]:
        row = sine["lags"][0]
        assert row["omega_rad_s"] == pytest.approx(sine["thesis_omega_rad_s"], rel=0.01)
        assert row["measured_lag_deg"] == pytest.approx(row["theoretical_lag_deg"],
                                                        abs=tolerance_deg[sine["thesis_omega_rad_s"]])


def test_bad_scenario_input_exits_2(tmp_path, short_current, capfd):
    r = run_cli(capfd, "run", "nope")
    assert r.returncode == 2 and "unknown scenario" in r.stderr
    r = run_cli(capfd, "run", "pid_simulation", "--current", short_current, "--duration", "5", "--out", tmp_path / "x")
    assert r.returncode == 2 and "lasts" in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()  # refused before anything was written


def test_eq_5_1_and_the_momentum_of_a_half_cycle():
    # eq 5.1 with the contract's numbers: sqrt(2 x 11.2 mm x 1 kg x 33 N) = 0.86 N s
    assert momentum_capacity_ns(0.0112, 1.0, 33.0) == pytest.approx(0.86, abs=0.005)
    # a 5 m/s^2, 25 Hz half sine changes the velocity by 2 A / w
    t = np.arange(0, 0.2, 1e-5)
    w = 2 * np.pi * 25.0
    a = 5.0 * np.sin(w * t) * (t < 0.02)
    out = peak_momentum(t, a, 12.0)
    assert out["delta_v_mps"] == pytest.approx(2 * 5.0 / w, rel=1e-4)
    assert out["momentum_ns"] == pytest.approx(12.0 * 2 * 5.0 / w, rel=1e-4)


@pytest.mark.slow
def test_momentum_budget_reports_eq_5_1s_capacity_what_each_axis_needs_and_no_reduction(tmp_path, short_current, capfd):
    cur = np.loadtxt(short_current, delimiter=",", skiprows=1)
    two_axis = tmp_path / "cur_xy.csv"
    two_axis.write_text(current_csv_text(cur[:, 0], np.column_stack([cur[:, 1], 0.5 * cur[:, 1]])))
    r = _run(capfd, "momentum_budget", "--current", str(two_axis), "--out", str(tmp_path / "mb"))
    assert r.returncode == 0, r.stderr
    res = read_result(tmp_path / "mb" / "results.json")
    assert res["available_ns"] == pytest.approx(0.86, abs=0.005)
    assert res["mass_moved_kg"] == pytest.approx(12.0, abs=0.1)  # hand unit + FOUP, as the thesis counts it
    assert set(res["needed"]) == {"x", "y"}
    # open loop only: no closed-loop metric (a "reduction" of the open loop against itself) is reported
    assert set(res["runs"]) == {"open_loop"} and "metrics" not in res and "reduction" not in r.stdout
    assert "reduction" not in json.dumps(res)


def test_peak_ratios_match_controlled_peaks_of_the_same_sign():
    t = np.arange(0, 1.0, 1e-4)
    x = np.sin(2 * np.pi * 4 * t) * 1e-3
    rows = peak_ratios(t, x, {"half": 0.5 * x, "shifted": np.sin(2 * np.pi * 4 * (t - 0.01)) * 1e-3})
    assert len(rows) == 8  # four maxima, four minima
    for r in rows:
        assert r["half_ratio"] == pytest.approx(0.5, rel=1e-6)
        assert r["shifted_ratio"] == pytest.approx(1.0, abs=0.01)  # found within the +-50 ms window
        assert np.sign(r["shifted_m"]) == np.sign(r["open_loop_m"])


@pytest.mark.slow
def test_testbed_pid_vs_dobc_writes_table_4_2(tmp_path, short_current, capfd):
    r = _run(capfd, "testbed_pid_vs_dobc", "--current", str(short_current), "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    res = read_result(tmp_path / "results.json")
    assert set(res["runs"]) == {"open_loop", "pid", "dobc", "pid_thesis", "dobc_thesis"}
    assert res["main_controller"] == "dobc"
    # the runs' progress, as a log shows it (stderr is not a terminal here): a start and an end line
    assert "closed-loop runs: started (5 run)" in r.stderr and "closed-loop runs: 5/5 run in" in r.stderr
    assert res["table_4_2"] and {"pid_ratio", "dobc_ratio"} <= set(res["table_4_2"][0])
    for row in res["table_4_2"]:  # Table 4.2's ratio: each controlled peak over its open-loop peak
        assert row["pid_ratio"] == pytest.approx(row["pid_m"] / row["open_loop_m"])
        assert row["dobc_ratio"] == pytest.approx(row["dobc_m"] / row["open_loop_m"])
    assert res["threshold_30_percent_m"] == pytest.approx(0.3 * res["runs"]["open_loop"]["hand_unit_x"])
    # the recording holds every run results.json reports, the thesis recipes included
    stats = subprocess.run([rerun_executable(), "rrd", "stats", str(tmp_path / "recording.rrd")], capture_output=True,
                           text=True)
    assert stats.returncode == 0, stats.stderr
    for name in res["runs"]:
        assert f"/hand_unit/x/{name}:" in stats.stdout and f"/control_vca/x/stroke/{name}:" in stats.stdout, name
    # the console: Table 4.2 at the few largest open-loop peaks only (results.json keeps every row) ...
    lines = r.stdout.splitlines()
    head = next(i for i, line in enumerate(lines) if line.lstrip().startswith("peak"))
    shown = lines[head + 1:head + 1 + testbed_pid_vs_dobc.SHOWN_PEAKS]
    assert len(res["table_4_2"]) > testbed_pid_vs_dobc.SHOWN_PEAKS
    assert all(re.match(r"\s*\d+ ", line) for line in shown) and lines[head + 1 + len(shown)].startswith("largest")
    largest = max(abs(row["open_loop_m"]) for row in res["table_4_2"])
    for line in shown:  # ... none of them a ratio to a negligible peak
        assert abs(float(line.split()[2])) * 1e-6 >= testbed_pid_vs_dobc.RATIO_FLOOR_SHARE * largest
    # ... and each controller's largest peak with its change vs open loop signed (negative: smaller)
    change = -100 * res["metrics"]["hand_unit_x"]["reduction"]
    dobc = next(line for line in lines if line.startswith("twin DOBC"))
    assert f" {change:+.0f} % " in dobc and not re.search(r"\(\+\d+ %\)", r.stdout)
    assert re.search(r"^thesis DOBC .* -74 % ", r.stdout, re.M)
    # a peak made worse is said in words, as the FOUP scenarios say it
    for name, m in (("pid", res["pid_metrics"]), ("dobc", res["metrics"])):
        assert bool(res["worse_than_open_loop"][name]) == (-100 * m["hand_unit_x"]["reduction"] >= 0.5)
    assert ("worse than open loop:" in r.stdout) == any(res["worse_than_open_loop"].values())


def test_the_testbed_summary_says_in_words_which_controller_made_the_peak_worse(capsys):
    """Each twin controller that made the largest hand-unit peak larger is named with its change, and where to look."""
    def metrics(open_peak, closed_peak):
        return {"hand_unit_x": {"open_loop_peak": open_peak, "closed_loop_peak": closed_peak,
                                "reduction": 1 - closed_peak / open_peak}, "end_stop_hits": 0}

    worse, better = metrics(6.5e-4, 7.15e-4), metrics(6.5e-4, 3.0e-4)
    res = {"table_4_2": [], "metrics": better, "pid_metrics": worse, "within_threshold": {},
           "thesis_recipe_metrics": {"pid_thesis": better, "dobc_thesis": better},
           "worse_than_open_loop": {"pid": worse_signals(worse),
                                    "dobc": worse_signals(better)}}
    testbed_pid_vs_dobc.print_summary(testbed_pid_vs_dobc.Result(None, {}, 0.0, res))
    line = [t for t in capsys.readouterr().out.splitlines() if t.startswith("worse than open loop")]
    assert line == [line[0]] and line[0].startswith("worse than open loop: twin PID hand_unit_x +10 %. A loop")
    assert "`oht-twin run loop_sensitivity --scene hand_unit_x`" in line[0]


def test_table_4_2_on_the_console_leaves_out_ratios_to_near_zero_peaks(monkeypatch):
    monkeypatch.setattr(testbed_pid_vs_dobc, "SHOWN_PEAKS", 5)
    table = [{"t_s": 0.1 * k, "open_loop_m": v, "pid_m": 1e-5, "pid_ratio": 1e-5 / abs(v), "dobc_m": 1e-5,
              "dobc_ratio": 1e-5 / abs(v)} for k, v in enumerate([-2.3e-6, 6e-4, -4e-4, 3e-4, 2e-4, 1e-4, -5e-5])]
    shown = testbed_pid_vs_dobc.shown_peaks(table)
    assert [k for k, _ in shown] == [2, 3, 4, 5, 6]  # the five largest, in time order
    floor = testbed_pid_vs_dobc.RATIO_FLOOR_SHARE * 6e-4
    assert testbed_pid_vs_dobc.ratio_text(table[0], "dobc", floor) == "n/a (peak < 60 um)"
    assert testbed_pid_vs_dobc.ratio_text(table[1], "dobc", floor) == "0.017"


@pytest.mark.parametrize("scenario,axes", [("foup_x_dobc", "x"), ("foup_xy_x_only", "xy"), ("foup_xy_dobc", "x")])
@pytest.mark.slow
def test_foup_dobc_scenarios_report_hand_unit_and_foup_peaks(tmp_path, short_current, scenario, axes, capfd):
    """Each FOUP scenario reports both peaks per axis it plays; an X-only current on the two-axis scene is the X-only
    experiment whichever scenario plays it: ``x_only`` and Figure 4-11's thesis numbers, not 4-12's."""
    cur = np.loadtxt(short_current, delimiter=",", skiprows=1)
    values = cur[:, 1:] if axes == "x" else np.column_stack([cur[:, 1], 0.5 * cur[:, 1]])
    path = tmp_path / "cur.csv"
    path.write_text(current_csv_text(cur[:, 0], values))
    r = _run(capfd, scenario, "--current", str(path), "--out", str(tmp_path / "o"))
    assert r.returncode == 0, r.stderr
    res = read_result(tmp_path / "o" / "results.json")
    for a in axes:
        assert {f"hand_unit_{a}", f"foup_acc_{a}"} <= set(res["metrics"])
    if scenario == "foup_xy_x_only":  # Y is not disturbed: its open-loop motion is X's cross-talk only
        assert res["x_only"] is True and "the disturbance's Y current (peak 0.40 A) is not played" in r.stdout
        assert res["runs"]["open_loop"]["hand_unit_y"] < 0.2 * res["runs"]["open_loop"]["hand_unit_x"]
    if scenario == "foup_xy_dobc":
        assert res["x_only"] is True and res["thesis"] == foup_dobc.thesis_peaks("4-11")


def test_the_foup_summary_says_in_words_which_peaks_got_worse(capsys):
    """A peak the loop made larger is named under the table with its change (in its unit where the open loop leaves
    the signal nearly still), and on a user's record with the shares of its displacement below 3 Hz, at 5-15 Hz and
    above 15 Hz; one that rounds to no change, or got smaller, is not; with none worse the line is left out."""
    def metric(open_peak, closed_peak):
        return {"open_loop_peak": open_peak, "closed_loop_peak": closed_peak, "reduction": 1 - closed_peak / open_peak}

    metrics = {"hand_unit_x": metric(4.5e-4, 4.9e-4), "foup_acc_x": metric(0.21, 0.2101),
               "foup_acc_y": metric(0.23, 0.30), "end_stop_hits": 0, "saturation_fraction": 0.0}
    result = foup_dobc.Result("foup_xy_dobc", None, {}, {"metrics": metrics, "thesis_recipe_metrics": metrics,
                                                         "thesis": foup_dobc.thesis_peaks("4-12")})
    foup_dobc.print_summary(result)
    out = capsys.readouterr().out.splitlines()
    assert out[0].endswith("thesis recipe   thesis")  # the project's own reference: the thesis' column as it is
    line = [t for t in out if t.startswith("worse than open loop")]
    assert line == [line[0]] and "hand_unit_x +9 %, foup_acc_y +30 %." in line[0] and "foup_acc_x" not in line[0]
    # an axis nearly still open loop (below 1 % of the largest hand-unit peak) is said in its unit
    metrics["hand_unit_y"] = metric(5e-8, 1.7e-6)
    foup_dobc.print_summary(result)
    line = [t for t in capsys.readouterr().out.splitlines() if t.startswith("worse than open loop")]
    assert "hand_unit_y 0.05 -> 1.7 um (nearly still open loop)" in line[0] and "+3300 %" not in line[0]
    del metrics["hand_unit_y"]
    assert "this record" not in line[0]  # no record: nothing said of one
    # a user's record: its displacement's share where the magnets have authority, per axis
    bands = [[0.0, 3.0], [3.0, 5.0], [5.0, 15.0], [15.0, 30.0], [30.0, 500.0]]
    result.results["record_displacement_band_shares"] = {
        "bands_hz": bands, "axes": {"x": [0.79, 0.11, 0.10, 0.0, 0.0], "y": [0.08, 0.01, 0.70, 0.13, 0.08]}}
    foup_dobc.print_summary(result)
    line = [t for t in capsys.readouterr().out.splitlines() if t.startswith("worse than open loop")]
    # the loops amplify on both sides of their cut: a record above 15 Hz is named as one below 3 Hz is
    assert ("this record has x 79 / 10 / 0 %, y 8 / 70 / 21 % of its displacement power below 3 Hz / at 5-15 Hz, where "
            "the magnets have authority / above 15 Hz (the project's kinds, docs/reference_kinds.md: joint-rings "
            "0 / 94 / 3 %, which the DOBC cuts; broadband 95 / 1 / 0 %, where it harms)") in line[0]
    assert "below its 5-15 Hz cut" in line[0] and "and above it" in line[0]
    assert "`oht-twin run robustness_families --record CSV` judges every shipped controller" in line[0]
    assert "`oht-twin run loop_sensitivity`" in line[0]
    for sig in ("hand_unit_x", "foup_acc_y"):
        metrics[sig] = metric(1.0, 0.8)
    foup_dobc.print_summary(result)
    assert "worse than open loop" not in capsys.readouterr().out


def test_gains_that_make_the_loop_unstable_are_refused_before_any_run_exit_2(tmp_path, short_current, capfd):
    """1 A/um on the hand unit: the sampled loop has a pole outside the unit circle (~143 Hz). The saturated
    actuator would keep it bounded (a limit cycle, not a runaway), so it is found in the linear loop."""
    out = tmp_path / "o"
    r = run_cli(capfd, "run", "testbed_pid_vs_dobc", "--current", short_current, "--gains", "1,0,0.0002,0", "--out", out)
    assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1
    assert "unstable" in r.stderr and "|z| = 1.0" in r.stderr and " Hz" in r.stderr
    assert not out.exists()


def test_a_loop_that_runs_away_stops_with_time_and_signal_and_keeps_the_finished_runs(tmp_path, short_current):
    huge = np.full((20000, 1), 1e5)  # A: far beyond any force limit
    with pytest.raises(DivergenceError, match=r"diverged at t = [0-9.]+ s: hand_unit_pos_x"):
        run_each({"open_loop": lambda: run("hand_unit_x", np.zeros((500, 1)), None),
                  "pushed": lambda: run(_unlimited("hand_unit_x"), huge, None)}, tmp_path, {})
    res = read_result(tmp_path / "results.json")
    assert res["partial"] is True and set(res["runs"]) == {"open_loop"} and "hand_unit_pos_x" in res["stopped"]


def _unlimited(scene):
    model = load_model(scene, friction=True)
    model.actuator_forcelimited[:] = 0
    model.actuator_ctrllimited[:] = 0
    return model


@pytest.mark.parametrize("gains,why", [("1,2,3", "got 3 values"), ("a,b,c,d", "comma-separated numbers"),
                                       # said as given, not in SI (-200 A/m)
                                       ("0.006,0.025,-0.0002,0", "KP_MM = -0.0002 (in the thesis' um units, as "
                                                                 "given) must be finite and >= 0"),
                                       # a gain far off: its loop's pole said in three digits, not three hundred
                                       ("1e300,1,1,1", "unstable on the scene's lumped model (closed-loop pole |z| = 4e+297 at")])
def test_bad_gains_are_refused_before_any_work(tmp_path, short_current, gains, why, capfd):
    r = run_cli(capfd, "run", "foup_x_dobc", "--current", short_current, "--gains", gains, "--out", tmp_path / "x")
    assert r.returncode == 2 and why in r.stderr and len(r.stderr.strip().splitlines()) == 1
    assert not (tmp_path / "x").exists()


def test_an_interrupted_scenario_leaves_what_it_has_marked_partial(tmp_path):
    done = {}

    def interrupted():
        raise KeyboardInterrupt

    def first():
        done["open_loop"] = run("hand_unit_x", np.zeros((500, 1)), None)
        return done["open_loop"]

    with pytest.raises(KeyboardInterrupt):
        run_each({"open_loop": first, "dobc": interrupted}, tmp_path, {"scene": "hand_unit_x"})
    res = read_result(tmp_path / "results.json")
    assert res["partial"] is True and set(res["runs"]) == {"open_loop"} and res["stopped"] == "dobc: interrupted"

    def pipe_closed():  # the progress bar's or a summary's write, once the reader of the output left (| head)
        raise BrokenPipeError(32, "Broken pipe")

    with pytest.raises(BrokenPipeError):
        run_each({"open_loop": lambda: done["open_loop"], "dobc": pipe_closed}, tmp_path, {"scene": "hand_unit_x"})
    res = read_result(tmp_path / "results.json")
    assert res["partial"] is True and res["stopped"] == "dobc: the reader of its output left (a closed pipe)"


@pytest.mark.slow
def test_tune_dobc_ranks_a_grid_on_tuning_references_and_judges_the_best_and_the_shipped_point_on_held_out_ones(
        tmp_path, capfd):
    """Bookkeeping on one tuning and two held-out references (the scenario's default judges on ten): the best point
    and the shipped one (observer gain 0.6; measured to rank second here, so two points are judged) are judged on
    both held-out references, each with its tuning rank, the median and worst of the per-reference worst signal,
    its hits, and its place among the judged points (hit-free first, then by median)."""
    r = _run(capfd, "tune_dobc", "--scene", "hand_unit_x", "--seeds", "100", "--grid", "observer_gain=0.6,1.0",
             "--duration", "1", "--judge-seeds", "0,7", "--judge-top", "1", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    res = read_result(tmp_path / "results.json")
    assert res["partial"] is False and res["seeds"] == [100] and len(res["ranked"]) == 2
    assert res["duration_s"] == 1.0  # what was tuned on: each reference's first second
    scores = [row["score"] for row in res["ranked"]]
    assert scores == sorted(scores, reverse=True) and res["best"] == res["ranked"][0]
    for row in res["ranked"]:  # the score is the worst reduction of a hit-free point
        assert row["score"] == pytest.approx(min(min(x["reductions"].values()) for x in row["runs"]))
        assert all(x["end_stop_hits"] == 0 for x in row["runs"])
    judged = res["judged"]
    assert judged["seeds"] == [0, 7]
    shipped = [p for p in judged["points"] if p["shipped"]]
    assert len(judged["points"]) == 2 and len(shipped) == 1 and shipped[0]["point"] == {"observer_gain": 0.6}
    ranks = {json.dumps(row["point"]): i + 1 for i, row in enumerate(res["ranked"])}
    assert [p["tuning_rank"] for p in judged["points"]] == [ranks[json.dumps(p["point"])] for p in judged["points"]]
    assert judged["points"][0]["tuning_rank"] == 1
    for p in judged["points"]:
        worst = [min(x["reductions"].values()) for x in p["runs"]]
        assert [x["seed"] for x in p["runs"]] == [0, 7]
        assert p["median"] == pytest.approx(np.median(worst)) and p["worst"] == pytest.approx(min(worst))
        assert p["end_stop_hits"] == sum(x["end_stop_hits"] for x in p["runs"])
    by_place = sorted(judged["points"], key=lambda p: p["held_out_rank"])
    assert [p["held_out_rank"] for p in by_place] == [1, 2]
    assert [(p["end_stop_hits"] > 0, -p["median"]) for p in by_place] == sorted((p["end_stop_hits"] > 0, -p["median"])
                                                                               for p in judged["points"])
    assert res["kind"] == "joint-rings" and "held out (2 joint-rings references never tuned on" in r.stdout
    assert (tmp_path / "tune_dobc.png").exists()


def test_a_shipped_tuning_outside_the_grid_is_judged_on_a_row_of_its_own(monkeypatch, capsys):
    """``tune_dobc.judge`` with a grid that does not hold the shipped tuning (observer gain 0.6): the shipped point
    is judged besides the best, with no tuning rank or score ('-' in the table, not 'hit'), and the figure gives it
    a row of its own. The runs are stood in for by a reduction that grows with the observer gain."""
    def evaluate(model, axes, cases, tuning):
        return [{"seed": c.seed, "reductions": {"hand_unit_x": tuning.observer_gain / (1 + c.seed)},
                 "end_stop_hits": 0, "stroke_peak_m": 0.005} for c in cases]

    monkeypatch.setattr(tune_dobc, "evaluate", evaluate)
    cases = [tune_dobc.Case(seed, None, {}) for seed in (0, 1, 2)]
    rows = tune_dobc.ranked([{"point": {"observer_gain": g}, "tuning": asdict(replace(TWIN_TUNING, observer_gain=g)),
                              "score": g / 3, "runs": []} for g in (0.8, 1.0)])
    judged = tune_dobc.judge(None, "x", cases, rows, 1, progress=False)
    best, shipped = judged["points"]
    assert best["point"] == {"observer_gain": 1.0} and best["tuning_rank"] == 1 and not best["shipped"]
    assert shipped["shipped"] and shipped["point"] == {} and shipped["tuning_rank"] is None
    assert shipped["tuning_score"] is None and shipped["median"] == pytest.approx(0.6 / 2)
    assert shipped["worst"] == pytest.approx(0.6 / 3) and shipped["worst_seed"] == 2
    assert (best["held_out_rank"], shipped["held_out_rank"]) == (1, 2)
    result = tune_dobc.Result(rows, {"kind": "joint-rings", "seeds": [100], "ranked": rows, "judged": judged})
    tune_dobc.print_summary(result)
    line = [ln for ln in capsys.readouterr().out.splitlines() if ln.rstrip().endswith("  shipped")]
    assert len(line) == 1 and line[0].split()[:3] == ["2", "(-)", "-"]
    fig = tune_dobc.figure(rows, judged)
    assert [t.get_text() for t in fig.axes[0].get_yticklabels()][-1] == "shipped (not in the grid)"


def test_tune_dobc_refuses_to_judge_on_a_reference_it_tunes_on(tmp_path, capfd):
    r = run_cli(capfd, "run", "tune_dobc", "--seeds", "100,101", "--judge-seeds", "5-101", "--out", tmp_path / "x")
    assert r.returncode == 2 and "--judge-seeds: seed 100 is in --seeds" in r.stderr and not (tmp_path / "x").exists()


@pytest.mark.parametrize("grid,why", [("nonsense=1", "NAME=V1"), ("q_rad_s=-5", "must be > 0"),
                                      ("observer_gain=x", "numbers"),
                                      ("centring_hz=4,1e6", "centring_hz=1e+06 is at or past the loop's Nyquist "
                                                            "frequency (5000 Hz at its 0.0001 s step)"),
                                      ("q_rad_s=1e5", "q_rad_s=100000 is at or past the loop's Nyquist"),
                                      ("centring_hz=4,4", "'centring_hz=4,4': a value given twice")])
def test_tune_dobc_refuses_a_bad_grid(tmp_path, grid, why, capfd):
    r = run_cli(capfd, "run", "tune_dobc", "--grid", grid, "--out", tmp_path / "x")
    assert r.returncode == 2 and why in r.stderr and not (tmp_path / "x").exists()


def test_gains_go_only_where_there_is_a_pi_to_take_them(tmp_path, short_current, capfd):
    r = _run(capfd, "momentum_budget", "--current", str(short_current), "--gains", "0.006,0.025,0.0002,0",
             "--out", str(tmp_path / "x"))
    assert r.returncode == 2 and "--gains" in r.stderr and not (tmp_path / "x").exists()
