"""oht-twin list and compare end to end."""
import argparse
import json
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import MODELS, ROOT, read_result, run_cli, scenario_parser
from sysid.csvio import current_csv_text
from twin import calibrate, cli, io


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "twin.cli", *args], capture_output=True, text=True, cwd=ROOT)


def test_list():
    r = _cli("list")
    assert r.returncode == 0
    assert "twin_vs_lumped" in r.stdout


@pytest.mark.slow
def test_compare_writes_json_and_bode(tmp_path, capfd):
    r = run_cli(capfd, "compare", "hand_unit_x", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    report = read_result(tmp_path / "compare.json")
    assert (tmp_path / "bode.png").stat().st_size > 10000
    assert report["thesis_eq"] == "3.8"
    curves = report["curves"]
    # 3.8: peaks 4 and 10.8 Hz (printed; the curve's own maxima are 3.92 and 10.18), dip 4.2 Hz
    assert len(curves["thesis"]["resonances_hz"]) == 2 and len(curves["thesis"]["antiresonances_hz"]) == 1
    assert curves["twin"]["rms_db_vs_thesis"] <= 1.5
    assert curves["twin"]["rms_db_vs_lumped"] < 0.5
    td = report["time_domain"]
    assert td["small_amplitude"]["nrmse"] < 0.05  # linear regime: twin and lumped model agree
    assert set(td) == {"small_amplitude", "large_amplitude", "large_amplitude_friction"}


@pytest.mark.slow
def test_sweep_writes_the_contract_files(tmp_path, capfd):
    r = run_cli(capfd, "sweep", "hand_unit_x", "--fmin", "2", "--fmax", "12", "--df", "0.5", "--quiet", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    lines = (tmp_path / "frf.csv").read_text().splitlines()
    assert lines[0] == "f_hz,mag,phase_deg" and len(lines) == 22
    fit = read_result(tmp_path / "fit.json")
    for key in ("num", "den", "poles_hz", "zeros_hz", "phase_lag_deg"):
        assert key in fit
    assert len(fit["den"]) == 5 and fit["den"][0] == 1.0  # eq 3.2: two pole pairs, monic
    assert (tmp_path / "bode.png").stat().st_size > 10000 and (tmp_path / "validation.png").exists()
    # the summary quotes the curve's peaks and dips, as the docs do, and the fitted factors apart
    feats = fit["features"]["fit"]
    assert f"fitted resonances {', '.join(f'{v:.2f}' for v in feats['resonances_hz'])} Hz" in r.stdout
    assert f"anti-resonances {', '.join(f'{v:.2f}' for v in feats['antiresonances_hz'])} Hz" in r.stdout
    assert "fitted factors" in r.stdout and f"{fit['zeros_hz'][0]:.3f}" in r.stdout
    lo, hi = fit["sweep"]["output_amplitude_m_min_max"]
    assert f"output {1e6 * lo:.0f}-{1e6 * hi:.0f} um against the 200 um target" in r.stdout


def test_reference_command_writes_the_contract_csv(tmp_path, capfd):
    r = run_cli(capfd, "reference", "--seed", "3", "--duration", "2", "--axes", "x", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    assert (tmp_path / "reference_acc.csv").read_text().splitlines()[0] == "time_s,acc_x_mps2"


def test_bad_sweep_input_exits_2_before_writing(tmp_path, capfd):
    out = tmp_path / "never"
    for args, needle in ((["foup_x", "--fmax", "6000"], "Nyquist"), (["foup_x", "--fmin", "5", "--fmax", "1"], "empty"),
                         (["foup_x", "--amplitude-um", "0"], "amplitude"),
                         (["foup_x", "--amplitude-um", "1e6"], "beyond the actuation VCA's stroke"),
                         (["foup_x", "--df", "1e-9"], "more than 10000"), (["foup_x", "--fmax", "1e9"], "Nyquist"),
                         (["hand_unit_x", "--axis", "y"], "axis y"),
                         (["foup_x", "--df", "0"], "df"),
                         (["hand_unit_x", "--fmin", "1", "--fmax", "1.5", "--df", "0.1"], "the fit needs >= 8")):
        r = run_cli(capfd, "sweep", *args, "--out", out)
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
        assert not out.exists()


@pytest.mark.slow
def test_an_interrupted_ilc_leaves_its_result_file_marked_partial(tmp_path, capfd):
    import os
    import signal
    import time

    assert run_cli(capfd, "reference", "--seed", "3", "--out", tmp_path / "r").returncode == 0
    ref = tmp_path / "r" / "reference_acc.csv"
    out = tmp_path / "ilc"
    # a suite started in the background by a shell without job control inherits SIGINT ignored, and Python
    # then keeps ignoring it: give the child Ctrl-C as a terminal would
    p = subprocess.Popen([sys.executable, "-m", "twin.cli", "ilc", "foup_xy", "--reference-acc", str(ref),
                          "--out", str(out), "--quiet"], cwd=ROOT, stderr=subprocess.PIPE, text=True,
                         preexec_fn=lambda: signal.signal(signal.SIGINT, signal.SIG_DFL))
    for _ in range(600):  # the folder appears once the input is checked, before the first iteration
        if out.is_dir():
            break
        time.sleep(0.05)
    time.sleep(1.0)
    p.send_signal(signal.SIGINT)
    err = p.communicate(timeout=120)[1]
    assert p.returncode == 130 and "interrupted" in err and len(err.strip().splitlines()) == 1
    res = read_result(out / "ilc.json")
    assert res == {"units": {}, "partial": True, "stopped": "ILC: interrupted"} and not (out / "current.csv").exists()
    assert os.listdir(out) == ["ilc.json"]


def test_a_run_stopped_while_it_writes_its_files_leaves_no_result_file_that_passes_for_finished(tmp_path, capfd,
                                                                                              monkeypatch):
    """The folder's result file says the run has not finished from the moment the folder is taken: a run stopped
    between its files (here at its first figure) leaves that, not an earlier run's finished result beside this
    run's files; a run that finishes writes its result whole."""
    out = tmp_path / "c"
    out.mkdir()
    (out / "compare.json").write_text('{"an earlier run": true}\n')

    def stopped(*_):
        raise KeyboardInterrupt

    monkeypatch.setattr(cli, "save_figure", stopped)
    r = run_cli(capfd, "compare", "hand_unit_x", "--out", out, "--quiet")
    assert r.returncode == 130 and 'the result file of a run cut short says "partial": true' in r.stderr
    assert json.loads((out / "compare.json").read_text()) == io.UNFINISHED
    monkeypatch.undo()
    assert run_cli(capfd, "compare", "hand_unit_x", "--out", out, "--quiet").returncode == 0
    assert "partial" not in read_result(out / "compare.json") and read_result(out / "compare.json")["curves"]


def test_an_interrupted_calibration_says_which_scenes_it_calibrated(capfd, monkeypatch):
    def fit(scene, **_):  # the first scene fitted at once, the second interrupted
        if scene == "foup_x":
            raise KeyboardInterrupt
        return {}, None

    monkeypatch.setattr(calibrate, "calibrate", fit)
    r = run_cli(capfd, "calibrate", "hand_unit_x", "foup_x", "foup_xy", "--dry-run")
    assert r.returncode == 130
    assert "interrupted: hand_unit_x calibrated; foup_x, foup_xy not (each scene file is written whole" in r.stderr


@pytest.mark.slow
def test_compare_on_a_foup_scene_says_where_the_linear_model_stops_holding(tmp_path, capfd):
    """foup_xy: the FOUP meets its clamp ends (gap 748 um) between 894 and 1069 um of hand unit (measured, seed 0);
    compare.json, amplitude.png and the summary line say so; stderr (not a terminal here) has a start and an end
    line for each phase that takes seconds."""
    r = run_cli(capfd, "compare", "foup_xy", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    for phase in ("time-domain comparison", "amplitude sweep"):
        assert f"{phase}: started" in r.stderr and f"{phase}: " in r.stderr.split(f"{phase}: started")[1]
    amp = read_result(tmp_path / "compare.json")["amplitude_sweep"]
    assert (tmp_path / "amplitude.png").stat().st_size > 10000
    assert amp["clamp_gap_m"] < amp["linear_up_to_hand_unit_m"] < amp["onset_hand_unit_m"] < 1.5 * amp["clamp_gap_m"]
    assert f"{amp['onset_hand_unit_m'] * 1e6:.0f} um" in r.stdout


def test_version_is_the_installed_package_version(capfd):
    import importlib.metadata

    r = run_cli(capfd, "--version")
    assert r.returncode == 0 and r.stdout.strip() == f"oht-twin {importlib.metadata.version('oht-twin')}"


def test_run_help_lists_every_scenario_and_exits_0(capfd):
    from twin.cli import scenarios

    r = run_cli(capfd, "run", "--help")
    assert r.returncode == 0 and "oht-twin run NAME" in r.stdout
    listed = [line.split()[0] for line in r.stdout.splitlines() if line.startswith("  ")]
    assert listed == list(scenarios())


def test_a_scenarios_usage_and_errors_name_oht_twin_run_name(capfd):
    r = run_cli(capfd, "run", "foup_x_dobc", "--bogus")
    assert r.returncode == 2 and "oht-twin run foup_x_dobc: error: unrecognized arguments: --bogus" in r.stderr
    r = run_cli(capfd, "run", "foup_x_dobc", "--help")
    assert r.returncode == 0 and r.stdout.startswith("usage: oht-twin run foup_x_dobc ")


@pytest.mark.parametrize("argv, needle", [
    (["twin_vs_lumped", "--duration", "0.001"], "--duration 0.001 s must be from 1 to 600 s"),
    (["twin_vs_lumped", "--duration", "nan"], "--duration nan s must be from 1 to 600 s"),
    (["robustness_families", "--duration", "1e6"], "--duration 1e+06 s must be from 1 to 600 s")])
def test_a_study_refuses_an_input_length_it_cannot_make_before_any_work(tmp_path, capfd, argv, needle):
    r = run_cli(capfd, "run", *argv, "--out", tmp_path / "never")
    assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, r.stderr
    assert not (tmp_path / "never").exists()


def test_a_bad_option_is_refused_in_one_line_by_every_parser(tmp_path, capfd):
    """argparse's own refusals (a negative seed, a value not among the choices, a number that is not one, and an
    unknown option to every command and scenario) come in one line naming the command, as every other refusal,
    before any work: no output folder."""
    out = tmp_path / "never"
    for argv, needle in ((["run", "pid_simulation", "--seed", "-1"], "argument --seed: -1 must be >= 0"),
                         (["run", "twin_vs_lumped", "--seed", "-1"], "argument --seed: -1 must be >= 0"),
                         (["run", "monte_carlo", "--seed", "x"], "argument --seed: 'x' must be a whole number >= 0"),
                         (["run", "foup_xy_dobc", "--kind", "bogus"], "argument --kind: invalid choice: 'bogus'"),
                         (["run", "foup_x_dobc", "--duration", "two"], "argument --duration: invalid float value"),
                         (["sweep", "hand_unit_x", "--df", "x"], "argument --df: invalid float value")):
        r = run_cli(capfd, *argv, "--out", str(out))
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, (argv, r.stderr)
        assert r.stderr.rstrip().endswith("--help lists the options)") and not out.exists()
    from twin.cli import scenarios

    commands = [["run", name] for name in scenarios()] + [[c] for c in ("list", "compare", "sweep", "ilc", "reference",
                                                                        "observer", "calibrate", "view")]
    for argv in commands:
        r = run_cli(capfd, *argv, "--no-such-option")
        assert r.returncode == 2 and len(r.stderr.strip().splitlines()) == 1, (argv, r.stderr)
        # a scenario names the option; a command with a required argument may name that first
        assert r.stderr.startswith(f"oht-twin {' '.join(argv)}: error: "), (argv, r.stderr)
        assert r.stderr.rstrip().endswith("--help lists the options)"), argv
        assert argv[0] != "run" or "unrecognized arguments: --no-such-option" in r.stderr, argv


def test_list_gives_each_scenario_its_whole_first_paragraph(capfd):
    """foup_xy_advanced's docstring opens with a paragraph that wraps over two lines: both are listed."""
    r = run_cli(capfd, "list")
    line = next(line for line in r.stdout.splitlines() if line.startswith("foup_xy_advanced "))
    assert line.rstrip().endswith("against the twin DOBC and the LP bound.")


def test_written_files_get_the_mode_an_ordinary_write_gives(tmp_path):
    import os

    from twin.io import write_atomic, write_json

    mask = os.umask(0o022)
    os.umask(mask)
    for path in (write_atomic(tmp_path / "a.csv", "x\n"), write_json(tmp_path / "results.json", {"a": 1})):
        assert os.stat(path).st_mode & 0o777 == 0o666 & ~mask


def _parsers():
    """Every parser a user meets: each ``oht-twin`` command's and each scenario's (caught as its ``main`` builds
    it, before it parses anything)."""
    root = cli.build_parser()
    out = {"oht-twin": root}
    for action in root._actions:
        if isinstance(action, argparse._SubParsersAction):
            out.update(action.choices)
    for path in sorted((ROOT / "scenarios").glob("*.py")):
        out[f"run {path.stem}"] = scenario_parser(path.stem)
    return out


#: scenarios with no long work to show a bar for (a linear loop's 600 frequencies; a reference generator)
NO_PROGRESS_BAR = {"loop_sensitivity", "reference_kinds"}


def test_every_scenario_with_a_progress_bar_takes_quiet_and_quiet_silences_it(tmp_path, capfd):
    """``--quiet`` is one option for every scenario that shows progress; on ``foup_x_dobc`` (a played 1 s
    current, no ILC) the runs' progress lines go with it and the summary stays."""
    lacking = [name for name, p in _parsers().items() if name.startswith("run ")
               and name[4:] not in NO_PROGRESS_BAR and "--quiet" not in {o for a in p._actions for o in a.option_strings}]
    assert not lacking, lacking
    t = np.arange(10000) * 1e-4  # the shortest current a scenario plays
    cur = tmp_path / "cur.csv"
    cur.write_text(current_csv_text(t, 0.2 * np.sin(2 * np.pi * 8.0 * t)))
    loud = run_cli(capfd, "run", "foup_x_dobc", "--current", cur, "--out", tmp_path / "loud")
    quiet = run_cli(capfd, "run", "foup_x_dobc", "--current", cur, "--quiet", "--out", tmp_path / "quiet")
    assert loud.returncode == quiet.returncode == 0, quiet.stderr
    assert "closed-loop runs" in loud.stderr and "closed-loop runs" not in quiet.stderr
    assert "foup_acc_x" in quiet.stdout


def test_every_option_has_help_naming_its_default_and_a_float_its_unit():
    missing = []
    for name, parser in _parsers().items():
        for a in parser._actions:
            if isinstance(a, (argparse._HelpAction, argparse._SubParsersAction, argparse._VersionAction)):
                continue
            h, flag = a.help or "", "/".join(a.option_strings) or a.dest
            if not h:
                missing.append(f"{name} {flag}: no help")
            if not (a.default is None or a.default is False) and "default" not in h.lower():
                missing.append(f"{name} {flag}: default {a.default!r} not named")
            if a.type is float and "[" not in h:
                missing.append(f"{name} {flag}: a float without its [unit]")
    assert not missing, "\n".join(missing)


def test_commands_refuse_what_they_cannot_do_in_one_line_before_any_work(tmp_path, capfd):
    """A scene under another name has no thesis TF to compare or calibrate against; an observer's --q must be a
    corner and belongs to a --scene observer; a reference seed is >= 0 and its length bounded."""
    models = tmp_path / "models"
    shutil.copytree(MODELS, models)
    own = models / "my_rig.xml"
    own.write_text((models / "scene_hand_unit_x.xml").read_text())
    out = tmp_path / "never"
    for argv, needle in ((["compare", own], "has no thesis transfer function"),
                         (["calibrate", own, "--dry-run"], "has no thesis transfer function"),
                         (["observer", "--scene", "foup_x", "--method", "tustin", "--q", "-5"], "--q -5.0 rad/s"),
                         (["observer", "--eq", "4.1", "--method", "tustin", "--q", "80"], "--q sets the low-pass"),
                         (["observer", "--eq", "4.1", "--method", "zoh", "--dt", "1e-12"], "--dt 1e-12 s must be from"),
                         (["reference", "--seed", "-1"], "argument --seed: -1 must be >= 0"),
                         (["compare", "hand_unit_x", "--seed", "-1"], "argument --seed: -1 must be >= 0"),
                         (["sweep", "hand_unit_x", "--seed", "-2"], "argument --seed: -2 must be >= 0"),
                         (["reference", "--duration", "1e6"], "split the record"),
                         (["reference", "--duration", "nan"], "--duration nan must be a number > 0"),
                         (["reference", "--hand-unit-peak-um", "0"], "hand-unit peak 0 um must be > 0")):
        r = run_cli(capfd, *argv, *([] if argv[0] == "calibrate" else ["--out", out]))
        assert r.returncode == 2 and needle in r.stderr and len(r.stderr.strip().splitlines()) == 1, (argv, r.stderr)
        assert not out.exists()
    assert own.read_text() == (models / "scene_hand_unit_x.xml").read_text()  # calibrate wrote nothing


def test_observer_out_writes_the_json_and_a_bode_figure(tmp_path, capfd):
    r = run_cli(capfd, "observer", "--scene", "foup_x", "--method", "zoh", "--out", tmp_path)
    assert r.returncode == 0, r.stderr
    written = json.loads((tmp_path / "observer.json").read_text())
    assert written["method"] == "zoh" and written["output_unit"].startswith("N per m")
    assert (tmp_path / "bode.png").stat().st_size > 10_000
