"""The physical limit (twin/studies/optimal_bound.py): analytic truths of the LP and of its linear model."""

import numpy as np
import pytest

from conftest import read_result, run_cli
from twin.actuator import Actuator, with_actuator
from twin.closed_loop import run
from twin.design.tuning import twin_dobc, twin_lqg, twin_pid, twin_shaped_dobc
from twin.errors import InputError
from twin.linearize import linearize
from twin.scenes import home_qpos, load_model
from twin.studies import optimal_bound as ob

DT = 0.005  # LP step [s]


def burst(n: int, dt: float, f_hz: float = 9.0, amp_a: float = 0.6) -> np.ndarray:
    """A decaying 9 Hz current burst on the X actuation VCA (a track-joint ring, like the reference's)."""
    t = np.arange(n) * dt
    return (amp_a * np.sin(2 * np.pi * f_hz * t) * np.exp(-t / 0.3))[:, None]


@pytest.fixture(scope="module")
def foup_x():
    model = load_model("foup_x")  # frictionless: the linear model is then the twin's own small-signal model
    cur = burst(int(1.0 / model.opt.timestep), model.opt.timestep)
    return model, cur, run(model, cur, None, axes="x")


def test_modal_path_reproduces_the_full_linearization(foup_x):
    """The modal, resampled path = the 10 kHz linearization driven by a current held over each LP step."""
    model, _, _ = foup_x
    path = ob.control_path(model, "x", DT)
    lin = linearize(model, home_qpos(model))
    A, b, c, d = lin.siso("control_x", "foup_acc", 0)
    _, _, cs, _ = lin.siso("control_x", "moving_mass_pos_x")
    step = int(round(DT / lin.dt))
    u = np.random.default_rng(0).uniform(-1, 1, 60)
    x = np.zeros((len(A), 1))
    acc, stroke = [], []
    for uk in u:
        acc.append((c @ x).item() + d.item() * uk)
        stroke.append((cs @ x).item())
        for _ in range(step):
            x = A @ x + b * uk
    pa, ps = path.response(u)
    assert np.max(np.abs(pa - acc)) < 1e-3 * np.max(np.abs(acc))
    assert np.max(np.abs(ps - stroke)) < 1e-6 * np.max(np.abs(stroke))
    assert path.modes_hz.max() < 0.4 / DT  # every kept mode below the LP's Nyquist with margin


def test_no_force_gives_the_open_loop_peak(foup_x):
    """F_max = 0: no current is allowed, so the best peak is the open loop's (on the LP grid)."""
    model, _, open_run = foup_x
    b, _ = ob.axis_bound(model, open_run, "x", Actuator(force_n=0.0), DT)
    step = int(round(DT / model.opt.timestep))
    grid_peak = np.max(np.abs(open_run.foup_acc[step - 1::step, 0]))
    assert b.peak_mps2 == pytest.approx(grid_peak, rel=1e-7)
    assert np.all(b.current_a == 0)


def test_bound_falls_with_force_and_stroke_and_plan_respects_limits(foup_x):
    model, _, open_run = foup_x
    peaks = []
    for force in (0.5, 2.0, 8.0):
        act = Actuator(force_n=force)
        b, path = ob.axis_bound(model, open_run, "x", act, DT)
        assert np.max(np.abs(b.current_a)) <= force / path.gear_n_per_a + 1e-9
        assert np.max(np.abs(b.stroke_m)) <= act.stroke_margin * act.stroke_m + 1e-9
        assert np.max(np.abs(b.acc_mps2)) <= 1.05 * b.peak_mps2 + 1e-6  # the least-stroke plan within slack
        peaks.append(b.peak_mps2)
    assert peaks[0] > peaks[1] > peaks[2]
    tight, _ = ob.axis_bound(model, open_run, "x", Actuator(force_n=8.0, stroke_m=1.5e-3), DT)
    assert tight.peak_mps2 > peaks[2] * 1.5  # a 1.5 mm stroke binds where 11.2 mm does not (open loop the magnet, on its weak spring, already drifts ~1 mm)


def test_the_bound_is_below_the_dobc_on_its_grid_and_its_plan_replays(foup_x):
    """On the bound's own grid the twin DOBC's FOUP peak is above the non-causal bound and below the open loop;
    the open loop achieves none of the possible reduction."""
    model, cur, open_run = foup_x
    closed = run(model, cur, twin_dobc(model, "x"), axes="x")
    section, plans = ob.bound_section(model, cur, "x", {"open_loop": open_run, "dobc": closed}, dt_s=DT,
                                      progress=False)
    e = section["foup_acc_x"]
    assert e["peak"] < e["controllers"]["dobc"]["peak_lp_grid"] < e["open_loop_peak_lp_grid"]
    assert e["controllers"]["open_loop"]["share_of_possible_reduction"] == pytest.approx(0.0, abs=1e-12)
    assert 0 < e["controllers"]["dobc"]["share_of_possible_reduction"] < 1
    # the plan is a feedforward current; on the frictionless twin it does what the linear model said (up to
    # the peaks between the LP's 5 ms samples, measured +15 %)
    assert e["replayed_on_twin_peak"] < 1.3 * e["plan_acc_peak"]
    assert e["replayed_end_stop_hits"] == 0


@pytest.mark.slow
def test_no_shipped_controller_beats_the_bound_on_its_grid():
    """Every shipped controller (double PI, twin DOBC, shaped DOBC, LQG) on frictionless foup_xy, a 9 Hz burst
    on X and a later, smaller one on Y: on the LP's own grid each FOUP peak stays above the non-causal bound.
    Measured peak / bound: 4.4 (DOBC) to 8.4 (LQG) on X, 22 to 43 on Y; held at half the smallest."""
    model = load_model("foup_xy")
    x = burst(int(1.0 / model.opt.timestep), model.opt.timestep)[:, 0]
    cur = np.column_stack([x, 0.6 * np.concatenate([np.zeros(300), x[:-300]])])  # Y: 30 ms later, from rest
    runs = {"open_loop": run(model, cur, None, axes="xy")}
    for name, make in (("pid", twin_pid), ("dobc", twin_dobc), ("shaped_dobc", twin_shaped_dobc), ("lqg", twin_lqg)):
        runs[name] = run(model, cur, make(model, "xy"), axes="xy")
    section, _ = ob.bound_section(model, cur, "xy", runs, dt_s=DT, do_replay=False, progress=False)
    floor = {"x": 2.2, "y": 11.0}
    for a in "xy":
        e = section[f"foup_acc_{a}"]
        for name in ("pid", "dobc", "shaped_dobc", "lqg"):
            c = e["controllers"][name]
            assert c["peak_over_bound"] > floor[a], (a, name, c)
            assert 0.0 < c["share_of_possible_reduction"] < 1.0, (a, name, c)


def test_with_actuator_resizes_the_control_vca():
    model = load_model("foup_xy")
    act = Actuator(force_n=20.0, stroke_m=0.02, moving_mass_kg=0.5)
    m = with_actuator(model, act)
    for a in "xy":
        assert m.body(f"moving_mass_{a}").mass[0] == 0.5
        assert tuple(m.jnt_range[m.joint(f"moving_mass_{a}").id]) == (-0.02, 0.02)
        i = m.actuator(f"control_{a}").id
        assert m.actuator_ctrlrange[i][1] * m.actuator_gear[i, 0] == pytest.approx(20.0)
    assert model.body("moving_mass_x").mass[0] == 1.0  # the original is untouched
    # eq 5.1 with the thesis' actuator: P_max = sqrt(2 x 11.2 mm x 1 kg x 33 N) = 0.86 N s (section 5.2)
    assert Actuator().momentum_ns() == pytest.approx(0.86, abs=0.005)


@pytest.mark.parametrize("kwargs", [{"force_n": -1.0}, {"stroke_m": 0.0}, {"moving_mass_kg": float("nan")},
                                    {"stroke_margin": 1.5}])
def test_bad_actuator_is_refused(kwargs):
    with pytest.raises(InputError):
        Actuator(**kwargs)


def test_bad_lp_step_and_scene_are_refused(foup_x):
    model, _, open_run = foup_x
    with pytest.raises(InputError, match="multiple"):
        ob.axis_bound(model, open_run, "x", Actuator(), 0.00123)
    with pytest.raises(InputError, match="no FOUP"):
        ob.require_foup(load_model("hand_unit_x"), "hand_unit_x")


@pytest.mark.slow
def test_cli_writes_the_bound_in_results(tmp_path, capfd):
    """``oht-twin run optimal_bound``: bound.foup_acc_x.peak in results.json, every controller against it."""
    dt = 1e-4
    n = int(1.2 / dt)
    cur = burst(n, dt)
    csv = tmp_path / "current.csv"
    csv.write_text("time_s,current_x_A\n" + "\n".join(f"{k * dt:.6f},{v:.9f}" for k, v in enumerate(cur[:, 0])))
    out = tmp_path / "out"
    proc = run_cli(capfd, "run", "optimal_bound", "--scene", "foup_x", "--current", str(csv), "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    res = read_result(out / "results.json")
    e = res["bound"]["foup_acc_x"]
    assert 0 < e["peak"] < res["metrics"]["foup_acc_x"]["closed_loop_peak"]
    assert set(e["controllers"]) == {"open_loop", "pid", "dobc", "dobc_thesis"}
    assert (out / "optimal_bound.png").stat().st_size > 0
    bad = run_cli(capfd, "run", "optimal_bound", "--scene", "hand_unit_x", "--current", str(csv), "--out", str(tmp_path / "bad"))
    assert bad.returncode == 2 and "no FOUP" in bad.stderr and not (tmp_path / "bad").exists()
    step = run_cli(capfd, "run", "optimal_bound", "--scene", "foup_x", "--bound-dt-ms", "0.123", "--out", str(tmp_path / "step"))
    assert step.returncode == 2 and "multiple" in step.stderr and not (tmp_path / "step").exists()
    # the study runs the shipped controllers beside the bound: they need force, and stroke past their governor's margin
    for argv, why in ((["--force-n", "0"], "--force-n 0.0 must be > 0 for a controller"),
                      (["--stroke-mm", "0.3"], "--stroke-mm 0.3: a controller's stroke governor keeps 0.5 mm free")):
        r = run_cli(capfd, "run", "optimal_bound", "--scene", "foup_x", *argv, "--out", str(tmp_path / "act"))
        assert r.returncode == 2 and why in r.stderr and not (tmp_path / "act").exists()
