"""robustness_families: every controller on every family, judged against the open loop of the same input."""

import numpy as np
import pytest

from conftest import read_result, run_cli
from foreign_references import ring_reference_csv
from twin import disturbance
from twin import metrics as twin_metrics
from twin.closed_loop import run
from twin.errors import ControllerFailure, InputError
from twin.harness import controller_file
from twin.scenes import load_model
from twin.studies import robustness_families as rf


def test_slow_forcing_is_at_the_actuation_vcas_full_current():
    model = load_model("foup_xy")
    inputs = rf.slow_forcing(model, "xy", 2.0)
    assert set(inputs) == {"step", "chirp", *(f"sine_{f:g}hz" for f in rf.SLOW_SINES_HZ)}
    for cur in inputs.values():
        assert np.max(np.abs(cur[:, 0])) == pytest.approx(rf.full_current(model, "xy")[0], rel=1e-3)
        assert np.all(cur[0] == 0.0)  # from rest


@pytest.mark.slow
def test_the_scenario_summarizes_its_own_runs(tmp_path, capfd):
    """The summary is the per-input rows' own median / worst / hits; the goal follows from the summary. A user's
    record (rings at random times, 1.5 s at 1 kHz, X only) is one more family, with the
    replay check `oht-twin ilc` would print kept beside it."""
    own = _controller_file(tmp_path)
    record = ring_reference_csv(2, tmp_path / "rings.csv", duration_s=1.5, fs_hz=1000.0, axes=1)
    proc = run_cli(capfd, "run", "robustness_families", "--scene", "foup_x", "--controllers", "pid,dobc", "--seeds", "0",
                   "--impact-seeds", "0,1", "--duration", "1", "--nudges", "2", "--no-scan", "--quiet", "--controller-file", own,
                   "--record", record, "--out", str(tmp_path / "o"))
    assert proc.returncode == 0, proc.stderr
    tmp_path = tmp_path / "o"
    res = read_result(tmp_path / "results.json")
    assert res["partial"] is False and set(res["families"]) == {*rf.FAMILIES, rf.RECORDS}
    assert list(res["families"][rf.RECORDS]) == ["rings"] and list(res["record_checks"]) == ["rings"]
    check = res["record_checks"]["rings"]
    assert str(record) in check["source"] and check["conditioning"]["highpass_hz"] == 1.0
    assert f"record rings: the open-loop replay on the twin: x: NRMSE 1-30 Hz " \
           f"{check['open_loop_replay']['x']['nrmse_1_30hz']:.3f}" in proc.stdout
    assert all(f"  {w}" in proc.stdout.splitlines() for w in check["warnings"])
    x_slow = check["record_displacement_band_shares"]["axes"]["x"][0]  # where the record's motion sits, said too
    assert f"  this record has x {100 * x_slow:.0f} / " in proc.stdout
    assert res["controllers"] == ["pid", "dobc", "idle"]
    for rows in res["families"].values():  # a controller that gives no current changes no peak
        for row in rows.values():
            assert all(abs(v) < 1e-12 for v in row["controllers"]["idle"]["reductions"].values())
    for family, rows in res["families"].items():
        for c in ("pid", "dobc"):
            sm = res["summary"][family][c]
            runs = [r["controllers"][c] for r in rows.values()]
            red = [r["reductions"]["foup_acc_x"] for r in runs]
            assert sm["median_reduction"]["foup_acc_x"] == pytest.approx(np.median(red))
            assert sm["worst_reduction"]["foup_acc_x"] == pytest.approx(min(red))
            assert sm["end_stop_hits"] == sum(r["end_stop_hits"] for r in runs)
            assert sm["clamp_impacts"] == sum(r["clamp_impacts"] for r in runs)
            assert sm["inputs_with_clamp_impacts"] == sum(r["clamp_impacts"] > 0 for r in runs)
            assert sm["open_loop_inputs_with_clamp_impacts"] == sum(row["open_loop_clamp_impacts"] > 0
                                                                    for row in rows.values())
            for r, row in zip(runs, rows.values()):
                opened = row["open_loop"]["foup_acc_x"]
                assert r["reductions"]["foup_acc_x"] <= 1.0 and opened > 0
                # the change beyond the floor: against the largest of the open loop and its nudged copies
                for s, beyond in r["beyond_floor"].items():
                    closed = (1.0 - r["reductions"][s]) * row["open_loop"][s]
                    top = max(row["open_loop"][s], row["open_loop_floor"]["nudged_max"][s])
                    assert beyond == pytest.approx(closed / top - 1.0, rel=1e-9, abs=1e-12)
                assert r["harm_beyond_floor"] == max(r["beyond_floor"].values()) <= r["harm"] + 1e-12
            assert sm["worst_harm_beyond_floor"] == max(r["harm_beyond_floor"] for r in runs)
        floors = res["open_loop_floor"]["families"][family]
        for s, f in floors.items():
            assert f["floor"] == max(row["open_loop_floor"]["floor"][s] for row in rows.values())
            for row in rows.values():  # upwards: how far the largest nudged peak lies above the open loop's
                fl = row["open_loop_floor"]
                up = max(fl["nudged_max"][s] / row["open_loop"][s] - 1.0, 0.0)
                assert fl["floor_up"][s] == pytest.approx(up, rel=1e-9, abs=1e-15) and up <= fl["floor"][s] + 1e-15
    for c, per in res["no_harm"].items():  # the worst harm over every input but the chirp, against 3 %
        for family, e in per.items():
            judged = {n: r["controllers"][c] for n, r in res["families"][family].items() if n != "chirp"}
            assert e["worst_harm"] == max(r["harm"] for r in judged.values()) and e["met"] == (e["worst_harm"] <= 0.03)
            assert e["worst_harm_beyond_floor"] == max(r["harm_beyond_floor"] for r in judged.values())
    for c, g in res["goal"].items():
        sm = res["summary"]["broadband"][c]
        assert g["met"] == (sm["median_reduction"]["foup_acc_x"] >= 0.35 and sm["worst_reduction"]["foup_acc_x"] >= 0.0
                            and sm["end_stop_hits"] == 0)
    assert (tmp_path / "robustness_families.png").stat().st_size > 0


def test_an_axis_the_input_leaves_nearly_still_is_left_out_of_the_harm_medians_and_worst(capsys):
    """An X-only input on foup_xy leaves the hand unit's Y nearly still open loop (1.0 um beside X's 710 um, measured;
    under 1 % of the largest of its kind): a percentage of almost nothing is not harm, so its change is kept in the
    row but left out of the harm, the no-harm verdict and the family's medians and worst (null where every input
    leaves it still). The FOUP's Y, shaken to 3.5 % of its X by the coupling, is judged. The summary and figure do
    with that."""
    assert twin_metrics.nearly_still({"hand_unit_x": 1e-3, "hand_unit_y": 0.9e-5, "foup_acc_x": 1.0,
                                      "foup_acc_y": 0.02, "moving_mass_stroke_y": 0.0}) == ["hand_unit_y"]
    model = load_model("foup_xy", friction=True)
    cur = rf.impact_currents(2, float(model.opt.timestep), "x", 0.5)
    s = rf.study(model, "foup_xy", {rf.RECORDS: {"x only": rf.on_axes(cur, "x", "xy")}},
                 rf.Controllers(model, "xy", ["pid"]), scan=False, nudges=0, progress=False)
    res = s.results
    row = res["families"][rf.RECORDS]["x only"]
    assert row["nearly_still_open_loop"] == ["hand_unit_y"]
    red = row["controllers"]["pid"]["reductions"]
    assert set(red) == {"hand_unit_x", "hand_unit_y", "foup_acc_x", "foup_acc_y"}  # kept, as measured
    # the still axis' peak grows by +132 % (1.0 -> 2.3 um, measured); every judged signal's falls by 10-11 %
    assert -red["hand_unit_y"] > 1.0 and row["controllers"]["pid"]["harm"] < 0
    assert row["controllers"]["pid"]["harm"] == max(-red["hand_unit_x"], -red["foup_acc_x"], -red["foup_acc_y"])
    sm = res["summary"][rf.RECORDS]["pid"]
    assert sm["median_reduction"]["hand_unit_y"] is None and sm["worst_reduction"]["hand_unit_y"] is None
    assert sm["median_reduction"]["foup_acc_y"] == red["foup_acc_y"]
    assert res["no_harm"]["pid"][rf.RECORDS]["worst_harm"] == row["controllers"]["pid"]["harm"]
    rf.print_summary(s)
    assert rf.figure(s) is not None


#: a controller of a user's own, as a file: no current at all (so it must change nothing)
OWN_CONTROLLER = """
import numpy as np

NAME = "idle"


class Idle:
    def __init__(self, n_axes):
        self.n_axes = n_axes

    def reset(self, batch):
        self.batch = batch

    def step(self, x_hu, x_mm):
        return np.zeros((self.batch, self.n_axes))


def make(model, axes):
    return Idle(len(axes))
"""


def _controller_file(tmp_path, text=OWN_CONTROLLER, name="idle_controller.py"):
    path = tmp_path / name
    path.write_text(text)
    return path


def test_a_controller_of_your_own_is_judged_beside_the_shipped_ones(tmp_path, capsys):
    """Loaded from its file, run through the same loop and judged the same way; it has no linear law, and the
    linear loop says so instead of failing."""
    model = load_model("foup_x", friction=True)
    name, make = controller_file(_controller_file(tmp_path))
    controllers = rf.Controllers(model, "x", ["pid"], {name: make})
    cur = rf.impact_currents(2, float(model.opt.timestep), "x", 0.5)
    s = rf.study(model, "foup_x", {"impacts": {"seed 2": cur}}, controllers, scan=False, nudges=0, progress=False)
    row = s.results["families"]["impacts"]["seed 2"]["controllers"]
    assert set(row) == {"pid", "idle"} and row["idle"]["harm"] == 0.0 and row["pid"]["harm"] < 0
    lin = rf.linear_sensitivity(model, "x", controllers, f_hz=np.array([5.0, 10.0]))
    assert "no linear law" in lin["controllers"]["idle"]["no_linear_law"] and "loop_sensitivity" in lin["controllers"]["pid"]


def test_without_nudges_the_study_reports_no_floor_and_still_prints_and_draws(capsys):
    """``nudges=0``: no floor anywhere in the results; the summary and the figure do without it."""
    model = load_model("foup_x", friction=True)
    cur = rf.impact_currents(2, float(model.opt.timestep), "x", 0.5)
    s = rf.study(model, "foup_x", {"impacts": {"seed 2": cur}}, rf.Controllers(model, "x", ["pid"]), scan=False,
                 nudges=0, progress=False)
    res = s.results
    assert "open_loop_floor" not in res and "open_loop_floor" not in res["families"]["impacts"]["seed 2"]
    assert "worst_harm_beyond_floor" not in res["summary"]["impacts"]["pid"]
    rf.print_summary(s)
    assert "floor" not in capsys.readouterr().out
    assert rf.figure(s) is not None


def test_bad_options_are_refused_before_work(tmp_path, capfd):
    broken = _controller_file(tmp_path, "import numpy as np\n1 / 0\n", "broken.py")
    own = _controller_file(tmp_path)
    no_make = _controller_file(tmp_path, "NAME = 'x'\n", "no_make.py")
    not_one = _controller_file(tmp_path, "def make(model, axes):\n    return 42\n", "not_one.py")
    shadow = _controller_file(tmp_path, OWN_CONTROLLER.replace('NAME = "idle"', 'NAME = "pid"'), "shadow.py")
    flat = _controller_file(tmp_path, OWN_CONTROLLER.replace("np.zeros((self.batch, self.n_axes))", "0.0"), "flat.py")
    nan = _controller_file(tmp_path, OWN_CONTROLLER.replace("np.zeros((self.batch, self.n_axes))",
                                                            "np.full((self.batch, self.n_axes), np.nan)"), "nan.py")
    words = _controller_file(tmp_path, OWN_CONTROLLER.replace("np.zeros((self.batch, self.n_axes))",
                                                              "np.full((self.batch, self.n_axes), 'a')"), "words.py")
    complex_ = _controller_file(tmp_path, OWN_CONTROLLER.replace("np.zeros((self.batch, self.n_axes))",
                                                                 "np.zeros((self.batch, self.n_axes)) + 1j"), "cx.py")
    leaves = _controller_file(tmp_path, "import sys\nsys.exit(3)\n", "leaves.py")
    not_python = _controller_file(tmp_path, OWN_CONTROLLER, "controller.txt")
    twin_file = _controller_file(tmp_path, OWN_CONTROLLER, "twin_file.py")  # the same NAME as the idle file
    in_mm = tmp_path / "in_mm.csv"  # a record in mm/s^2: 1000x the motion it means
    in_mm.write_text("time_s,acc_x_mps2\n" + "".join(f"{k / 1000:g},{500 * np.sin(0.05 * k):.6g}\n"
                                                      for k in range(2000)))
    for args, needle in ((["--controllers", "mpc"], "--controllers"), (["--scene", "hand_unit_x"], "no FOUP"),
                         (["--controllers", "pid,,dobc"], "--controllers 'pid,,dobc': each must be one of"),
                         (["--controllers", ""], "--controllers '' leaves every shipped controller out, and no "
                                                 "--controller-file gives one of your own"),
                         (["--record", tmp_path / "none.csv"], "none.csv"),
                         (["--record", in_mm], "mm/s^2 reads 1000x"),
                         (["--record", in_mm, "--record", in_mm], "given twice"),
                         (["--scene", "foup_x", "--controllers", "shaped_dobc"], "shaped_dobc"),
                         (["--seeds", "x"], "--seeds"), (["--nudges", "-1"], "--nudges"),
                         (["--controller-file", tmp_path / "none.py"], "no such Python file"),
                         (["--controller-file", broken], "ZeroDivisionError"),
                         (["--controller-file", no_make], "defines no make"),
                         (["--scene", "foup_x", "--controllers", "pid", "--controller-file", not_one], "has no reset or step"),
                         (["--scene", "foup_x", "--controllers", "pid", "--controller-file", shadow],
                          "would hide the shipped one"),
                         (["--scene", "foup_x", "--controllers", "pid", "--controller-file", flat],
                          "controller 'idle': controller.step returned float of shape ()"),
                         (["--scene", "foup_x", "--controllers", "pid", "--controller-file", nan],
                          "controller 'idle': a first step from rest returned a non-finite current [[nan]] A"),
                         (["--scene", "foup_x", "--controllers", "pid", "--controller-file", words],
                          "controller 'idle': controller.step returned <U1 values; the loop needs the current [A] as "
                          "real numbers"),
                         (["--scene", "foup_x", "--controllers", "pid", "--controller-file", complex_],
                          "controller 'idle': controller.step returned complex128 values"),
                         (["--controller-file", leaves], "running the file failed: it called sys.exit(3)"),
                         (["--controller-file", not_python], "not a Python file (a controller file is NAME.py"),
                         (["--controller-file", own, "--controller-file", twin_file],
                          f"{own} and {twin_file} both give the controller NAME 'idle'")):
        out = tmp_path / "o"
        proc = run_cli(capfd, "run", "robustness_families", *args, "--out", out)
        assert proc.returncode == 2 and needle in proc.stderr and not out.exists(), proc.stderr


def test_a_controller_of_your_own_that_raises_midway_stops_its_run_and_the_study_goes_on(capsys):
    """A step that raises after 500 samples: that run is recorded as stopped, with the exception and the time, the
    others complete, and the summary says why; the same step raising from the all-Python loop stops at the same
    sample."""
    class Late:
        def reset(self, batch):
            self.k = 0

        def step(self, x_hu, x_mm):
            self.k += 1
            if self.k > 500:
                raise RuntimeError("my late bug")
            return np.zeros((1, 1))

    model = load_model("foup_x", friction=True)
    cur = rf.impact_currents(2, float(model.opt.timestep), "x", 0.5)
    for compiled in (True, False):
        with pytest.raises(ControllerFailure, match=r"controller.step raised RuntimeError: my late bug "
                                                    r"\(test_robustness_families.py, line \d+, in step\) at "
                                                    r"t = 0.0500 s") as err:
            run(model, cur, Late(), compiled=compiled)
        assert err.value.sample == 500 and isinstance(err.value.__cause__, RuntimeError)
    controllers = rf.Controllers(model, "x", ["pid"], {"late": lambda m, axes: Late()})
    s = rf.study(model, "foup_x", {"impacts": {"seed 2": cur}}, controllers, scan=False, nudges=0, progress=False)
    row = s.results["families"]["impacts"]["seed 2"]["controllers"]
    assert "my late bug" in row["late"]["diverged"] and "reductions" in row["pid"]
    assert "my late bug" in s.results["summary"]["impacts"]["late"]["first_stop"]
    rf.print_summary(s)
    assert "late         every run diverged or stopped; the first: controller.step raised RuntimeError" in \
        capsys.readouterr().out
    assert s.results["no_harm"]["late"]["impacts"]["met"] is False
    sens = rf.sensitivity(model, "x", controllers, f_hz=(8.0,), progress=False)  # the scan goes on too
    assert "my late bug" in sens["controllers"]["late"]["stopped"] and sens["controllers"]["late"]["at_hz"] == 8.0
    assert len(sens["controllers"]["pid"]["hand_unit"]["ratio"]) == 1


def test_the_sensitivity_scan_shows_the_loops_reduction_in_band_and_its_amplification_below():
    """On foup_x, 0.3 A sines: at 8 Hz the DOBC leaves 0.545 of the hand unit's open-loop amplitude and the PID
    0.362, at 1 Hz both amplify it a little (1.046, 1.060) -- feedback that reduces somewhere amplifies elsewhere.
    In this linear regime peak and first-harmonic ratios agree (measured within 4 %)."""
    model = load_model("foup_x")
    s = rf.sensitivity(model, "x", rf.Controllers(model, "x", ["dobc", "pid"]), f_hz=(1.0, 8.0), progress=False)
    for name, in_band in (("dobc", 0.545), ("pid", 0.362)):
        e = s["controllers"][name]["hand_unit"]
        low, band = e["harmonic_ratio"]
        assert band == pytest.approx(in_band, abs=0.03)
        assert 1.0 < low < 1.1 and e["max_harmonic_ratio"] == low and e["harmonic_at_hz"] == 1.0
        np.testing.assert_allclose(e["ratio"], e["harmonic_ratio"], rtol=0.08)


def test_the_linear_loop_reports_bodes_balance_and_the_yaw(tmp_path):
    """The study's linear part on foup_xy (PID, DOBC), driven as the scan drives: the Bode integral equal to the
    open loop's unstable-pole sum (0 for these stable loops, measured |error| <= 9.3e-7), the yaw left nearly
    undamped and its peak, between the grid's points, read, the FOUP's largest ratio next to the stinger path's
    notch, the DOBC's loop sensitivity below the hand unit's ratio where it cuts deepest; written with its units."""
    from twin.io import write_results
    from twin.result_units import unnamed

    model = load_model("foup_xy", friction=True)
    lin = rf.linear_sensitivity(model, "xy", rf.Controllers(model, "xy", ["pid", "dobc"]),
                                f_hz=np.geomspace(0.5, 50.0, 120))
    assert len(lin["f_hz"]) == 120 and lin["plant_least_damped_mode"]["zeta"] > 0.01
    for name, e in lin["controllers"].items():
        assert len(e["foup_acc"]["ratio"]) == len(e["loop_sensitivity"]["ratio"]) == 120
        assert e["unstable_log_sum"] == 0.0 and abs(e["bode_integral"]) < 2e-6
        assert e["least_damped_mode"]["zeta"] < 0.2 * lin["plant_least_damped_mode"]["zeta"]
    # the FOUP's largest ratio sits next to the stinger path's notch (29.4 Hz), the DOBC's deepest cut in band
    assert 25.0 < lin["controllers"]["dobc"]["foup_acc"]["at_hz"] < 35.0
    assert 9.0 < lin["controllers"]["dobc"]["foup_acc"]["min_at_hz"] < 14.0
    # at the closed-loop yaw, between the grid's points, driven as the scan drives: the DOBC's hand unit Y 5.87x,
    # the PID's 1.23x (measured), steady states that take 8300 / 835 s to build
    at_yaw = {n: max(lin["controllers"][n]["least_damped_peak"]["signals"]["hand_unit"].values(),
                     key=lambda v: v["ratio"]) for n in ("dobc", "pid")}
    assert at_yaw["dobc"]["ratio"] > 5.0 and 1.1 < at_yaw["pid"]["ratio"] < 1.3
    assert at_yaw["dobc"]["ratio"] > 3 * lin["controllers"]["dobc"]["hand_unit"]["max_ratio"]
    assert lin["controllers"]["dobc"]["least_damped_peak"]["build_up_s"] > 3600
    write_results(tmp_path / "results.json", {"sensitivity": {"linear": lin}})
    assert not unnamed(read_result(tmp_path / "results.json"))


def test_a_controller_of_your_own_that_reads_the_accelerometer_passes_the_first_step_from_rest():
    """The trial step before any work steps it as the loop does, with the accelerometer reading as a third
    argument; one whose step needs it and is given two readings would fail there for no fault of its own."""
    class Reads:
        reads_acceleration = True

        def reset(self, batch):
            self.batch = batch

        def step(self, x_hu, x_mm, a_hu):
            return np.zeros((self.batch, 2)) + 0.0 * a_hu

    model = load_model("foup_xy")
    c = rf.Controllers(model, "xy", [], {"reads": lambda m, axes: Reads()})
    assert c.names() == ["reads"]
    with pytest.raises(InputError, match=r"controller 'flat': controller.step returned float of shape \(\)"):
        rf.Controllers(model, "xy", [], {"flat": lambda m, axes: type("F", (), {"reset": lambda s, b: None,
                                                                                 "step": lambda s, h, m: 0.0})()})


@pytest.mark.parametrize("scenario", ["robustness_families", "foup_fidelity"])
def test_the_reference_studies_hand_the_ilc_model_update_to_every_reference_they_plan(scenario, tmp_path, capfd,
                                                                                     monkeypatch):
    """``--ilc-model-update`` reaches every planned reference (caught at the first plan, before any learning)."""
    asked = []

    def plan(*a, **kw):
        asked.append(kw.get("model_update"))
        raise InputError("caught")

    monkeypatch.setattr(disturbance, "plan_disturbance", plan)
    for flag, want in (([], False), (["--ilc-model-update"], True)):
        proc = run_cli(capfd, "run", scenario, *flag, "--out", tmp_path / "never")
        assert proc.returncode == 2 and "caught" in proc.stderr and asked[-1] is want
