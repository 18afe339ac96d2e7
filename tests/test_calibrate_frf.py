"""Calibrating a scene to a measured frequency response (``oht-twin calibrate SCENE --frf FRF.csv --out
COPY.xml``): a testbed that differs from the thesis' in known ways is recovered from its response, a response off in
gain is fitted in shape and its gain named, and a copy is written that loads from any folder. The "measured"
responses are the twin's own linearization of a scene with known changes, at its rest, on the sweep's 0.1 Hz grid."""
import json
import re

import numpy as np
import pytest

from conftest import run_cli
from sysid.csvio import frf_csv_text, read_frf_csv
from sysid.features import extrema, rms_db_error
from sysid.plant import InputError
from sysid.sweep import frequency_grid, sweep
from twin import calibrate, compare, identify
from twin.equilibrium import settle
from twin.scenes import home_qpos, load_model, resolve_scene


def _testbed(scene: str, scale: dict[str, float], band_hz: float) -> tuple[dict, np.ndarray, np.ndarray]:
    """The knob values of ``scene`` with ``scale`` applied, and their response at rest every 0.1 Hz to ``band_hz``."""
    model = load_model(scene)
    truth = {k: v * scale.get(k, 1.0) for k, v in calibrate.knob_values(model).items()}
    calibrate.apply(model, truth)
    f = np.round(np.arange(0.2, band_hz + 1e-9, 0.1), 6)
    return truth, f, calibrate.twin_response(model, f, settle(model))


def test_a_shipped_scene_refitted_to_its_thesis_tf_keeps_its_values():
    """The thesis fit from the lumped model's start lands on the shipped scene's values: measured within 0.15 %
    on hand_unit_x (its lightly damped frame's damping 2.0 %, a flat direction of the fit)."""
    shipped = calibrate.knob_values(load_model("hand_unit_x"))
    vals, _ = calibrate.calibrate("hand_unit_x", verbose=False)
    for k, v in shipped.items():
        assert vals[k] == pytest.approx(v, rel=0.04 if k == "frame_damping_Nspm" else 0.004), k


def test_a_testbed_with_a_stiffer_frame_clamp_and_softer_spring_is_recovered_from_its_response():
    """foup_x with its frame +20 %, clamp +15 % and actuation-VCA spring -10 %: the fit to that response (shape
    only, as the thesis TF is fitted) gives back the clamp to 1e-5 and the frame's stiffness as +15.7 % (3.6 % short
    of it), the spring as +1.5 %: the shape leaves the frame's stiffness, its mass and the spring a valley that the
    scene's values hold (twin.calibrate.PRIOR_WEIGHT). The twin meets the testbed's response anyway: measured 8e-5 dB
    RMS, its gain 1.2e-3 dB off and every resonance within 2.7e-6."""
    truth, f, h = _testbed("foup_x", {"frame_stiffness_Npm": 1.2, "clamp_stiffness_Npm": 1.15,
                                      "vca_spring_Npm": 0.9}, 15.0)
    before = calibrate.knob_values(load_model("foup_x"))
    vals, home = calibrate.calibrate("foup_x", frf=(f, h), verbose=False)
    assert vals["clamp_stiffness_Npm"] == pytest.approx(truth["clamp_stiffness_Npm"], rel=3e-5)
    assert vals["frame_stiffness_Npm"] / truth["frame_stiffness_Npm"] - 1 == pytest.approx(-0.036, abs=0.006)
    assert vals["vca_spring_Npm"] / before["vca_spring_Npm"] - 1 == pytest.approx(0.015, abs=0.006)
    model = load_model("foup_x")
    calibrate.apply(model, vals)
    rep = calibrate.fit_report(model, home, *calibrate.target_response("foup_x", (f, h)))
    assert rep["rms_db"] < 2e-4 and abs(rep["twin_over_target_db"]) < 2.5e-3
    np.testing.assert_allclose(rep["twin"]["resonances_hz"], rep["target"]["resonances_hz"], rtol=6e-6)


@pytest.mark.parametrize("seed", range(10))
def test_a_noisy_response_of_a_testbed_unlike_the_scene_is_met_in_shape(seed):
    """hand_unit_x with every knob changed by up to +-30 % (seeds 0-9, none tuned on), its response measured with
    1 % magnitude and 1 deg phase noise: the fitted twin meets the noiseless response to within 0.03 dB RMS
    (measured 0.006-0.015 dB over these seeds) and every resonance to 0.3 % (measured 0.14 % at worst)."""
    rng = np.random.default_rng(seed)
    model = load_model("hand_unit_x")
    scale = {k: float(np.exp(rng.uniform(-0.3, 0.3))) for k in calibrate.knob_values(model)}
    _, f, h = _testbed("hand_unit_x", scale, 25.0)
    noisy = h * (1 + 0.01 * rng.standard_normal(len(f))) * np.exp(1j * np.radians(rng.standard_normal(len(f))))
    vals, home = calibrate.calibrate("hand_unit_x", frf=(f, noisy), verbose=False)
    calibrate.apply(model, vals)
    rep = calibrate.fit_report(model, home, *calibrate.target_response("hand_unit_x", (f, h)))
    assert rep["rms_db"] < 0.03
    np.testing.assert_allclose(rep["twin"]["resonances_hz"], rep["target"]["resonances_hz"], rtol=3e-3)


def test_the_cli_writes_a_copy_that_loads_anywhere_and_names_a_gain_it_cannot_meet(tmp_path, capfd, monkeypatch):
    """A response twice the testbed's (a VCA of twice the force per ampere, say) is fitted in shape, its gain said
    as 0.5x; the copy is one file that loads from another folder, holds the fitted values, meets the response, and
    the shipped scene is untouched; a study run on it names its file."""
    truth, f, h = _testbed("foup_x", {"clamp_stiffness_Npm": 1.15}, 15.0)
    frf = tmp_path / "frf.csv"
    frf.write_text(frf_csv_text(f, 2.0 * h))
    shipped = resolve_scene("foup_x").read_bytes()
    out = tmp_path / "scene_foup_x.xml"
    r = run_cli(capfd, "calibrate", "foup_x", "--frf", str(frf), "--out", str(out))
    assert r.returncode == 0, r.stderr
    shipped_clamp = calibrate.knob_values(load_model("foup_x"))["clamp_stiffness_Npm"]
    assert f"clamp_stiffness_Npm {shipped_clamp:.5g} -> {truth['clamp_stiffness_Npm']:.5g}" in r.stdout
    assert "warning: at the fitted shape the twin moves 0.5x (-6.0 dB) as far per ampere as the response says" in r.stdout
    assert resolve_scene("foup_x").read_bytes() == shipped
    monkeypatch.chdir(tmp_path.parent)
    copy = load_model(out)
    assert calibrate.knob_values(copy)["clamp_stiffness_Npm"] == pytest.approx(truth["clamp_stiffness_Npm"], rel=1e-3)
    f_read, h_read = read_frf_csv(frf)
    assert calibrate.fit_report(copy, home_qpos(copy), f_read, h_read / 2.0)["rms_db"] < 0.003
    # a study on the copy says which file it ran, beside the scene's short name it keeps
    r = run_cli(capfd, "run", "loop_sensitivity", "--scene", str(out), "--controllers", "pid", "--out",
                str(tmp_path / "ls"))
    assert r.returncode == 0, r.stderr
    ran = json.loads((tmp_path / "ls" / "results.json").read_text())
    assert ran["scene"] == "foup_x" and ran["scene_file"] == str(out.resolve())


def test_compare_reads_a_scene_against_a_measured_response_and_a_copy_of_any_name_meets_its_own(tmp_path, capfd):
    """hand_unit_x's testbed with a frame 20 % stiffer: the shipped twin, compared with that response, has its
    first resonance 7.0 % low (sqrt(1.2) would be 9.5 %: the frame is one of the mode's springs) and its second
    within 1.2e-4 (measured), at 0.51 dB RMS; a copy holding the testbed's values, under a name that has no thesis
    TF, is fitted to the response and compared with it (not with a thesis TF, which it has none of)."""
    truth, f, h = _testbed("hand_unit_x", {"frame_stiffness_Npm": 1.2}, 25.0)
    rep = compare.frequency_report(compare.frequency_comparison("hand_unit_x", (f, h)))
    twin = rep["curves"]["twin"]
    assert twin["resonance_rel_error"] == pytest.approx([0.070, 0.0], abs=1e-3)
    assert twin["rms_db_vs_measured"] == pytest.approx(0.51, abs=0.02) and abs(rep["twin_over_measured_db"]) < 0.01
    vals, home = calibrate.calibrate("hand_unit_x", frf=(f, h), verbose=False)
    copy = calibrate.write_scene("hand_unit_x", vals, home, tmp_path / "scene_my_testbed.xml")
    frf = tmp_path / "frf.csv"
    frf.write_text(frf_csv_text(f, h))
    r = run_cli(capfd, "compare", str(copy), "--out", str(tmp_path / "plain"))
    assert r.returncode == 2 and "has no thesis transfer function" in r.stderr
    r = run_cli(capfd, "compare", str(copy), "--frf", str(frf), "--out", str(tmp_path / "cmp"), "--quiet")
    assert r.returncode == 0, r.stderr
    assert f"measured response {frf} (249 points, 0.2-25 Hz); twin RMS 0.00 dB" in r.stdout
    got = json.loads((tmp_path / "cmp" / "compare.json").read_text())
    assert got["frf_file"] == str(frf) and "thesis" not in got["curves"] and "thesis_eq" not in got
    assert got["curves"]["twin"]["rms_db_vs_measured"] < 6e-4  # measured 2.7e-4 dB: the fit, not the comparison
    # measured 1.6e-5 at worst, as the fit leaves them
    assert max(got["curves"]["twin"]["resonance_rel_error"] + got["curves"]["twin"]["antiresonance_rel_error"]) < 4e-5
    assert (tmp_path / "cmp" / "bode.png").is_file()
    # a response in rad/s reaching past the twin's Nyquist frequency: refused before any folder is made
    frf.write_text(frf_csv_text(f * 1000.0, h))
    r = run_cli(capfd, "compare", str(copy), "--frf", str(frf), "--out", str(tmp_path / "never"))
    assert r.returncode == 2 and "at or above the Nyquist frequency 5000 Hz" in r.stderr and "rad/s?" in r.stderr
    assert not (tmp_path / "never").exists()


@pytest.mark.slow
def test_a_copy_fitted_to_a_response_measured_with_friction_reproduces_that_measurement(tmp_path):
    """The shipped foup_x as the "testbed", measured as a testbed is: the lock-in sweep with its bearing friction
    on (1-12 Hz every 0.2 Hz, 5 lock-in periods). The copy fitted to that response, its friction in its fitted
    dampers (the default), swept the same way meets the measurement to 0.45 dB RMS and its resonances to 0.8 %
    (measured 0.21 dB, 0.4 %); given the thesis' 8 deg of Coulomb friction on top, the friction counts twice
    (measured 0.82 dB, the resonances 2.3 % off)."""
    grid = frequency_grid(1.0, 12.0, 0.2)

    def measure(scene):
        setup = identify.prepare_sweep(scene, friction=True)
        res = sweep(setup.plant, grid, input=setup.actuator, output=setup.sensor, periods=5, progress=False)
        return res.response

    measured = measure("foup_x")
    errors = {}
    for name, lag in (("fitted", None), ("twice", 8.0)):
        vals, home = calibrate.calibrate("foup_x", frf=(grid, measured), friction_lag_deg=lag, verbose=False)
        (tmp_path / name).mkdir()
        copy = calibrate.write_scene("foup_x", vals, home, tmp_path / name / "scene_foup_x.xml")
        h = measure(copy)
        res, want = extrema(grid, h)["resonances_hz"], extrema(grid, measured)["resonances_hz"]
        assert len(res) == len(want) == 3, (name, res, want)
        errors[name] = (rms_db_error(h, measured), max(abs(a / b - 1) for a, b in zip(res, want)))
        # the fitted copy has no Coulomb friction of its own, the other the thesis' (0.47 N measured)
        friction_n = load_model(copy, friction=True).dof_frictionloss.max()
        assert friction_n == (0.0 if lag is None else pytest.approx(0.47, rel=0.1))
    assert errors["fitted"][0] < 0.45 and errors["fitted"][1] < 0.008
    assert errors["twice"][0] > 2 * errors["fitted"][0] and errors["twice"][1] > 2 * errors["fitted"][1]


@pytest.mark.parametrize("rows, argv, needle", [
    ("f_hz,mag,phase_deg\n" + "".join(f"{1 + i},1e-4,0\n" for i in range(5)), ["--out", "copy.xml"],
     "has 5 frequencies, need at least 10"),
    ("f_hz,mag,phase_deg\n" + "".join(f"{1 + (i % 7)},1e-4,0\n" for i in range(30)), ["--out", "copy.xml"],
     "not strictly increasing"),
    ("f_hz,mag,phase_deg\n" + "".join(f"{1 + i},{-1e-4 if i == 3 else 1e-4},0\n" for i in range(30)),
     ["--out", "copy.xml"], "f_hz and mag must be > 0"),
    ("freq,amp,phase\n1,1,0\n", ["--out", "copy.xml"], "header must be f_hz,mag,phase_deg"),
    ("f_hz,mag,phase_deg\n" + "".join(f"{30 + i},1e-4,0\n" for i in range(30)), ["--out", "copy.xml"],
     "frf.csv: the frequency response has 0 points in 0.2-15 Hz"),
    ("f_hz;mag;phase_deg\n1;1;0\n", ["--out", "copy.xml"], "separated by commas, not semicolons"),
    ("f_hz,mag,phase_deg\n" + "".join(f"{1 + i},-60,0\n" for i in range(30)), ["--out", "copy.xml"],
     "a magnitude in dB? write mag as 10^(dB/20)"),
    (None, ["--out", "scene_hand_unit_x.xml"], "names a copy of hand_unit_x, and it would hold foup_x"),
    (None, ["--out", "copy.txt"], "a scene file ends in .xml"),
    (None, ["--out", "nowhere/scene_foup_x.xml"], "does not exist"),
    (None, ["--out", str(resolve_scene("foup_x"))], "is in the project's models folder"),
    (None, ["--out", str(resolve_scene("foup_x").parent / "common.xml")], "is in the project's models folder"),
    (None, [], "--frf on the shipped scene foup_x needs --out COPY.xml"),
    (None, ["--out", "copy.xml", "--friction-lag-deg", "90"], "--friction-lag-deg 90 goes with --frf and must be"),
    (None, ["--out", "copy.xml", "--friction-lag-deg", "-1"], "--friction-lag-deg -1 goes with --frf and must be"),
    (None, ["--out", "copy.xml", "--friction-lag-deg", "nan"], "--friction-lag-deg nan goes with --frf and must be"),
], ids=["few", "unsorted", "negative", "header", "out_of_band", "semicolons", "db", "other_name", "suffix", "folder",
        "shipped", "include", "in_place",
        "lag_90", "lag_negative", "lag_nan"])
def test_bad_calibrate_input_is_refused_in_one_line_before_any_fit(tmp_path, capfd, monkeypatch, rows, argv, needle):
    monkeypatch.chdir(tmp_path)
    frf = tmp_path / "frf.csv"
    truth = _testbed("foup_x", {}, 15.0)
    frf.write_text(rows if rows is not None else frf_csv_text(truth[1], truth[2]))
    shipped = resolve_scene("foup_x").read_bytes()
    r = run_cli(capfd, "calibrate", "foup_x", "--frf", str(frf), *argv)
    assert r.returncode == 2 and needle in r.stderr and r.stderr.count("\n") == 1, r.stderr
    assert resolve_scene("foup_x").read_bytes() == shipped and sorted(p.name for p in tmp_path.iterdir()) == ["frf.csv"]


@pytest.mark.parametrize("transform, warning", [
    (lambda f, h: (f, 1e3 * h), "(-60.0 dB) as far per ampere as the response says: the actuation VCA's force per "
                                "ampere (its gear, 22 N/A in the scene) or a mass differs from the testbed's, or the "
                                "response is not in m/A; a ratio like this is a unit's: mm/A, or m/s^2 per A?"),
    (lambda f, h: (f, -h), "off the twin's: a current or a sensor of the other sign (add 180 to phase_deg)"),
    (lambda f, h: (f, -(2 * np.pi * f) ** 2 * h), "the response has 2 resonances and 1 anti-resonances in the band, "
                                                   "the fitted twin 3 and 2"),
    (lambda f, h: (2 * np.pi * f, h), "a response of another scene, frequencies not in Hz or a phase not in degrees?"),
    (lambda f, h: (2 * np.pi * f, h), "ended at the fit's range (3x the scene's value, or the knob's own bound)"),
], ids=["mm", "sign", "acceleration", "rad_s", "rad_s_range"])
def test_a_response_in_the_wrong_units_is_fitted_and_named(tmp_path, capfd, transform, warning):
    """The unchanged foup_x's response in mm/A, of the other sign, as an acceleration per ampere, and with its
    frequencies in rad/s: each is fitted as it comes and the console says what looks wrong (measured: -60.0 dB;
    the phase 180 deg off; 2 / 1 peaks and dips against the twin's 3 / 2 for the acceleration; for rad/s fewer in
    the band than the twin's, and knobs at the fit's range)."""
    _, f, h = _testbed("foup_x", {}, 15.0)
    frf = tmp_path / "frf.csv"
    frf.write_text(frf_csv_text(*transform(f, h)))
    r = run_cli(capfd, "calibrate", "foup_x", "--frf", str(frf), "--dry-run")
    assert r.returncode == 0 and warning in r.stdout, r.stdout


def test_a_response_outside_the_scenes_band_is_refused_by_the_api_too():
    with pytest.raises(InputError, match="has 0 points in 0.2-25 Hz"):
        calibrate.target_response("hand_unit_x", (np.arange(30.0, 60.0), np.ones(30, dtype=complex)))


def test_a_response_calibrates_one_named_scene_and_a_lag_goes_with_a_response(capfd):
    for argv, needle in ((["--frf", "frf.csv"], "--frf and --out calibrate one scene: name it"),
                         (["hand_unit_x", "foup_x", "--out", "scene_x.xml"], "--frf and --out calibrate one scene"),
                         (["foup_x", "--friction-lag-deg", "8", "--dry-run"], "goes with --frf")):
        r = run_cli(capfd, "calibrate", *argv)
        assert r.returncode == 2 and needle in r.stderr


@pytest.mark.parametrize("bad, why", [
    ((np.array([1.0, 2.0, np.nan]), np.ones(3, complex)), "finite"),
    ((np.array([1.0, 2.0, 2.0]), np.ones(3, complex)), "strictly increasing"),
    ((np.array([1.0, 2.0, 3.0]), np.array([1.0, 0.0, 1.0], complex)), "|response| > 0"),
    ((np.array([1.0, 2.0]), np.ones(3, complex)), "of one length"),
], ids=["nan", "repeated", "zero", "lengths"])
def test_the_api_refuses_a_response_it_cannot_fit_before_any_work(bad, why):
    with pytest.raises(InputError, match=re.escape(why)):
        calibrate.calibrate("hand_unit_x", frf=bad, verbose=False)
