"""The FOUP clamp's ends: the stop's impact, the linear regime it leaves alone, and where bumping starts."""
import os

import mujoco
import numpy as np
import pytest

from conftest import read_result
from controllers.constants import FOUP_PULSE_WIDTH_S, SWEEP_AMPLITUDE_M
from sysid.sweep import sweep
from twin import calibrate, compare, disturbance, names
from twin.clamp_stroke import ClampStop, apply_stop, played_travel_m, read_stop
from twin.identify import prepare_sweep
from twin.learn_disturbance import clamp_ends_reason, clamp_warning
from twin.linearize import linearize
from twin.physics import Physics
from twin.plant import TwinPlant
from twin.scenes import home_qpos, load_model


def test_stop_round_trips_through_solref():
    stop = ClampStop(8e-4, 0.02, 0.5)
    back = ClampStop.from_solref(stop.gap_m, stop.solref())
    assert back.contact_s == pytest.approx(0.02, rel=1e-12)
    assert back.restitution == pytest.approx(0.5, rel=1e-12)


@pytest.mark.parametrize("bad", [dict(gap_m=0.0), dict(contact_s=-1.0), dict(restitution=1.0),
                                 dict(restitution=float("nan"))])
def test_stop_refuses_nonphysical_values(bad):
    with pytest.raises(ValueError, match="clamp stop"):
        ClampStop(**{"gap_m": 8e-4, "contact_s": 0.02, "restitution": 0.5, **bad})


@pytest.mark.parametrize("scene", ["foup_x", "foup_xy"])
def test_shipped_stop_is_what_the_calibration_step_derives(scene):
    """Gap = margin x the 200 um sweep's clamp travel; contact = eq 5.1's 19.8 ms pulse; the calibrated rebound."""
    model = load_model(scene)
    derived = calibrate.clamp_stop_values(model, home_qpos(model))
    for axis in ("x", "y") if scene == "foup_xy" else ("x",):
        stop = read_stop(model, axis)
        # the scene file keeps 6 significant digits
        assert stop.gap_m == pytest.approx(derived["clamp_gap_m"], rel=1e-5)
        assert stop.contact_s == pytest.approx(FOUP_PULSE_WIDTH_S, rel=1e-4)
        assert stop.restitution == pytest.approx(derived["clamp_restitution"], rel=1e-4)


def test_impact_lasts_the_contact_time_and_rebounds_at_the_restitution():
    """The FOUP sent into its clamp end at 0.04 m/s (eq 5.1's pulse: half of 0.077 m/s): the time spent past the
    gap and the rebound speed are the stop's. Measured: 20.1 ms for 19.8 ms (1.5 %), rebound 0.49 for 0.5."""
    model = load_model("foup_x")
    stop = read_stop(model, "x")
    physics = Physics.from_model(model)
    physics.reset_to_home()
    data = physics.data.ptr
    j = model.joint(names.clamp("x")).id
    qa, va = model.jnt_qposadr[j], model.jnt_dofadr[j]
    rest = float(data.qpos[qa])
    data.qpos[qa] = rest + 0.9 * stop.gap_m
    data.qvel[va] = 0.04
    inside, v_in, v_out = 0, None, None
    for _ in range(5000):
        mujoco.mj_step(model, data)
        past = data.qpos[qa] - rest > stop.gap_m
        if past:
            inside += 1
            v_in = float(data.qvel[va]) if v_in is None else v_in
        elif v_in is not None:
            v_out = float(data.qvel[va])
            break
    assert v_out is not None
    assert inside * model.opt.timestep == pytest.approx(stop.contact_s, rel=0.04)
    assert -v_out / v_in == pytest.approx(stop.restitution, abs=0.05)


@pytest.mark.parametrize("scene", ["foup_x", "foup_xy"])
def test_stop_leaves_the_linearization_unchanged(scene):
    """At home the FOUP sits well inside its gap: the small-signal model (and every fitted TF) is the same."""
    model = load_model(scene)
    with_stop = linearize(model, home_qpos(model))
    apply_stop(model, None)
    without = linearize(model, home_qpos(model))
    np.testing.assert_array_equal(with_stop.A, without.A)
    np.testing.assert_array_equal(with_stop.B, without.B)


@pytest.mark.parametrize("scene", ["foup_x", "foup_xy"])
@pytest.mark.slow
def test_sweep_at_200_um_is_unchanged_by_the_stop(scene):
    """The thesis' 200 um lock-in sweep over the band of the FOUP's largest swing (3-6.5 Hz: the clamp travels
    up to 4.1x / 3.3x the hand unit there) measures the same response with and without the stop, to 2x the
    measured difference: 1e-16 on foup_x; 4.9e-3 on foup_xy, at 5.75 Hz next to its 5.77 Hz anti-resonance,
    where the sweep runs at 1.06x its target and the clamp just reaches its stop. So the fitted extrema cannot
    move by 1 %."""
    grid = (3.0, 6.5, 0.25)
    responses = []
    for stop in ("shipped", None):
        setup = prepare_sweep(scene, grid=grid, timestep=2e-4)
        if stop is None:
            apply_stop(setup.model, None)
        plant = TwinPlant(setup.model, inputs=[setup.actuator], outputs=[setup.sensor])
        r = sweep(plant, setup.f_hz, input=setup.actuator, output=setup.sensor,
                  target_amplitude=SWEEP_AMPLITUDE_M, progress=False)
        responses.append(r.response)
    np.testing.assert_allclose(responses[0], responses[1], rtol=1e-2 if scene == "foup_xy" else 1e-12)


def test_amplitude_sweep_departs_from_linear_only_once_the_foup_reaches_its_clamp_end():
    """Below the gap the twin's FOUP peak per hand-unit peak is one number (measured: constant to 0.02 %); at the
    first amplitude whose clamp travel passes the gap it jumps (measured on foup_x: 530 -> 3560 1/s^2 at 1.14 mm).
    The lumped model (unlimited clamp stroke) sits 16 % above the twin's linear value (measured 612 vs 530; it
    leaves out the hand unit's tilt and the cable geometry): held within 30 %, about twice that."""
    amp = compare.amplitude_sweep("foup_x", amplitudes_m=np.geomspace(100e-6, 1.5e-3, 8), duration_s=3.0)
    ratio = np.array(amp["twin"]["ratio_per_s2"])
    travel = np.array(amp["twin"]["clamp_travel_peak_m"])
    inside = travel < amp["clamp_gap_m"]
    assert inside[0] and not inside[-1]
    np.testing.assert_allclose(ratio[inside], ratio[0], rtol=1e-3)
    assert np.all(ratio[~inside] > 2.0 * ratio[0])
    assert amp["onset_hand_unit_m"] == pytest.approx(amp["twin"]["hand_unit_peak_m"][int(np.argmin(inside))])
    assert amp["lumped_ratio_per_s2"] == pytest.approx(ratio[0], rel=0.3)


def test_amplitude_sweep_peaks_are_a_python_driven_copys_bit_for_bit():
    """The sweep drives its copies side by side on a batch, in stretches shorter than the run, the last one
    shorter still, with more copies than threads: each copy's peaks equal those of one copy stepped from Python
    on its own MjData, at amplitudes inside the clamp's gap and past it (the FOUP's impacts)."""
    model = load_model("foup_x")
    scales = np.linspace(0.2, 2.0, (os.cpu_count() or 1) + 1)
    n = 2 * compare._STRETCH + 500
    force = np.outer(scales, 40.0 * np.sin(2 * np.pi * 6.0 * np.arange(n) * model.opt.timestep))
    got = np.array(compare.twin_foup_peaks(model, force))
    physics = Physics.from_model(model)
    act = model.actuator(names.disturbance("x")).id
    rows = [names.sensor_row(model, names.hand_unit_pos("x")), names.sensor_row(model, names.FOUP_ACC)]
    clamp = int(model.jnt_qposadr[model.joint(names.clamp("x")).id])
    for run, f in enumerate(force):
        physics.reset_to_home()
        data = physics.data.ptr
        rest = np.array([data.sensordata[rows[0]], data.sensordata[rows[1]], data.qpos[clamp]])
        peak = np.zeros(3)
        for c in f / physics.force_constants("x").disturbance:
            data.ctrl[act] = c
            mujoco.mj_step(model, data)
            now = np.array([data.sensordata[rows[0]], data.sensordata[rows[1]], data.qpos[clamp]])
            peak = np.maximum(peak, np.abs(now - rest))
        np.testing.assert_array_equal(got[:, run], peak)
    assert got[2, 0] < read_stop(model, "x").gap_m < got[2, -1]


def test_the_travel_a_played_current_gives_the_clamp_is_zero_at_rest_and_reaches_the_ends_when_driven_hard():
    """``played_travel_m`` from home: no current, next to no travel (home is the settled rest; with the friction
    on it moves by nanometres, measured 6e-9 m on X and 2e-8 m on the undriven Y slide); a 3 A sine at the FOUP's
    3.7 Hz anti-resonance (where the FOUP swings several times the hand unit) drives the clamp through its gap into
    the soft stop (measured 1.56 gaps), a 0.05 A one stays well inside (measured 0.19 of the gap). A scene without
    a FOUP has no clamp to report."""
    model = load_model("foup_x", friction=True)
    gap = read_stop(model, "x").gap_m
    t = np.arange(20000) * model.opt.timestep
    assert max(played_travel_m(model, np.zeros((2000, 1)), "x").values()) < 5e-8
    hard = played_travel_m(model, 3.0 * np.sin(2 * np.pi * 3.7 * t)[:, None], "x")["x"]
    gentle = played_travel_m(model, 0.05 * np.sin(2 * np.pi * 3.7 * t)[:, None], "x")["x"]
    assert gap <= hard < 2.0 * gap and gentle < 0.4 * gap
    assert played_travel_m(load_model("hand_unit_x", friction=True), np.zeros((100, 1)), "x") == {}


def test_a_record_that_drives_the_foup_onto_its_clamp_ends_is_named_in_one_line():
    metrics = {"x": {"clamp_travel_peak_m": 963e-6, "clamp_gap_m": 748e-6},
               "y": {"clamp_travel_peak_m": 450e-6, "clamp_gap_m": 748e-6}}
    line = clamp_warning(metrics)
    assert line.startswith("warning: the record drives the FOUP onto its clamp ends open loop (x: travel 963 um of a "
                           "748 um gap)")
    assert clamp_warning({"x": {**metrics["y"]}}) is None and clamp_warning({"x": {}}) is None


def test_a_disturbance_whose_open_loop_reaches_the_clamp_ends_is_named_and_its_travel_kept(tmp_path):
    """:func:`twin.disturbance.keep_clamp_check` on what a scenario plays: the 3 A sine at the 3.7 Hz
    anti-resonance (measured 1.56 gaps, above) is named in one line and its travel written to
    ``disturbance.json``; a 0.05 A one (0.19 of the gap) is kept there without a warning; a scene without clamp
    ends and a user's record (whose replay check holds the travel) add nothing. Only the driven axes are reported."""
    model = load_model("foup_x", friction=True)
    t = np.arange(20000) * model.opt.timestep

    def dist(amp, replay=None):
        return disturbance.Disturbance(t, amp * np.sin(2 * np.pi * 3.7 * t)[:, None], "x", "a sine", None, replay)

    for name in ("hard", "gentle", "hu", "record"):
        (tmp_path / name).mkdir()

    line = disturbance.keep_clamp_check(model, dist(3.0), tmp_path / "hard")
    check = read_result(tmp_path / "hard" / "disturbance.json")
    gap = read_stop(model, "x").gap_m
    # the scene's undriven Y slide is not reported
    assert check["source"] == "a sine" and set(check["open_loop_clamp"]) == {"x"}
    assert check["open_loop_clamp"]["x"]["clamp_gap_m"] == pytest.approx(gap)
    travel = check["open_loop_clamp"]["x"]["clamp_travel_peak_m"]
    assert 1.4 * gap < travel < 1.7 * gap
    assert line == (f"warning: the disturbance drives the FOUP onto its clamp ends open loop (x: travel "
                    f"{1e6 * travel:.0f} um of a {1e6 * gap:.0f} um gap): beyond the twin's linear range, where its "
                    f"FOUP peaks are impacts (docs/calibration.md)")
    assert disturbance.keep_clamp_check(model, dist(0.05), tmp_path / "gentle") is None
    assert read_result(tmp_path / "gentle" / "disturbance.json")["open_loop_clamp"]["x"]["clamp_travel_peak_m"] < 0.25 * gap
    assert disturbance.keep_clamp_check(load_model("hand_unit_x", friction=True), dist(3.0), tmp_path / "hu") is None
    assert disturbance.keep_clamp_check(model, dist(3.0, replay={}), tmp_path / "record") is None
    assert not (tmp_path / "hu" / "disturbance.json").exists() and not (tmp_path / "record" / "disturbance.json").exists()


def test_the_ilc_model_update_is_refused_where_the_current_drives_the_foup_onto_its_clamp_ends():
    """:func:`twin.learn_disturbance.clamp_ends_reason`, the ILC's model-update check: the 3 A sine at the 3.7 Hz
    anti-resonance (1.56 gaps, above) is named with its travel against the gap; a 0.05 A one (0.19 of the gap) and a
    scene without a FOUP clamp give no reason."""
    model = load_model("foup_x", friction=True)
    t = np.arange(20000) * model.opt.timestep
    sine = np.sin(2 * np.pi * 3.7 * t)[:, None]
    gap = read_stop(model, "x").gap_m
    reason = clamp_ends_reason(model, 3.0 * sine, "x")
    travel = played_travel_m(model, 3.0 * sine, "x")["x"]
    assert reason == f"the FOUP on its clamp ends (x: travel {1e6 * travel:.0f} um of a {1e6 * gap:.0f} um gap)"
    assert clamp_ends_reason(model, 0.05 * sine, "x") is None
    assert clamp_ends_reason(load_model("hand_unit_x", friction=True), 3.0 * sine, "x") is None
