"""Actuator sizing (twin/studies/actuator_sizing.py, scenarios/actuator_sizing.py): physical truths of the sweep."""
import copy
import importlib.util

import numpy as np
import pytest

from conftest import ROOT, read_result
from twin import cli
from twin.actuator import Actuator
from twin.closed_loop import run
from twin.errors import InputError
from twin.scenes import load_model
from twin.studies import actuator_sizing as sizing

_spec = importlib.util.spec_from_file_location("scenario_actuator_sizing", ROOT / "scenarios" / "actuator_sizing.py")
scenario = importlib.util.module_from_spec(_spec)
_spec.loader.exec_module(scenario)


def burst(n: int, dt: float, f_hz: float = 9.0, amp_a: float = 0.6) -> np.ndarray:
    """A decaying 9 Hz current burst on the X actuation VCA (a track-joint ring, like the reference's)."""
    t = np.arange(n) * dt
    return (amp_a * np.sin(2 * np.pi * f_hz * t) * np.exp(-t / 0.3))[:, None]


@pytest.fixture(scope="module")
def sweep():
    model = load_model("foup_x", friction=True)
    return sizing.Sweep(model, burst(int(0.8 / model.opt.timestep), model.opt.timestep), "x")


def test_momentum_column_is_eq_5_1():
    grid = scenario.parse_grid(scenario.DEFAULT_GRID)
    acts = sizing.grid_actuators(grid)
    assert len(acts) == 27 and sizing.THESIS_ACTUATOR in acts
    for a in acts:
        d = sizing.describe(a)
        assert d["momentum_ns"] == pytest.approx(np.sqrt(2 * a.stroke_m * a.moving_mass_kg * a.force_n), rel=1e-12)
    # section 5.2: sqrt(2 x 11.2 mm x 1 kg x 33 N) = 0.86 N s
    assert sizing.describe(sizing.THESIS_ACTUATOR)["momentum_ns"] == pytest.approx(0.86, abs=0.005)
    # doubling any one parameter multiplies the capacity by sqrt(2)
    big = sizing._actuator({"stroke_mm": 22.4})
    assert big.momentum_ns() / sizing.THESIS_ACTUATOR.momentum_ns() == pytest.approx(np.sqrt(2), rel=1e-12)


def test_cuts_go_through_the_thesis_actuator_one_parameter_at_a_time():
    grid = scenario.parse_grid(["force_n=10,66", "stroke_mm=5,25"])
    assert grid["moving_mass_kg"] == [1.0]  # left out: the thesis' value
    cuts = sizing.cut_actuators(grid)
    assert cuts[0] == sizing.THESIS_ACTUATOR and len(cuts) == 1 + 2 + 2
    assert sorted(sizing.changed(a) for a in cuts) == ["force_n", "force_n", "stroke_mm", "stroke_mm", "thesis"]
    full = sizing.grid_actuators(grid)
    assert len(full) == 4 + 1  # the thesis' VCA is added to a grid that misses it
    assert sizing.changed(Actuator(force_n=10.0, stroke_m=0.005)) == "several"


@pytest.mark.parametrize("item, why", [("force_n=-5,33", "positive"), ("stroke_mm=abc", "numbers"),
                                       ("moving_mass_kg=nan", "positive"), ("force_n=0", "positive"),
                                       ("mass=1", "NAME"), ("stroke_mm", "NAME"), ("force_n=1,inf", "positive"),
                                       # within the stroke governor's 0.5 mm margin the twin DOBC has no stroke
                                       ("stroke_mm=5,0.4", "stroke_mm=0.4: a controller's stroke governor keeps 0.5 mm")])
def test_bad_grid_values_are_refused(item, why):
    with pytest.raises(InputError, match=why):
        scenario.parse_grid([item])


def test_bad_grid_on_the_cli_exits_2_before_any_work(tmp_path, capsys):
    out = tmp_path / "out"
    assert cli.main(["run", "actuator_sizing", "--grid", "force_n=-1", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "force_n=-1" in err and len(err.strip().splitlines()) == 1
    assert not out.exists()  # refused before the output folder and the ILC


def test_a_heavier_magnet_starts_at_its_own_rest():
    """2 x 2 kg more magnet stretch the cables: from the scene's old home the FOUP rings with no input;
    with_actuator (sized_model) re-settles home and the scene stays at rest (the FOUP sensor reads ~0)."""
    model = load_model("foup_xy", friction=True)
    act = Actuator(moving_mass_kg=3.0)
    quiet = np.zeros((2000, 2))
    stale = copy.deepcopy(model)
    for a in "xy":
        stale.body_mass[stale.body(f"moving_mass_{a}").id] = 3.0
    raw = run(stale, quiet, None, axes="xy")
    settled = run(sizing.sized_model(model, act), quiet, None, axes="xy")
    assert np.max(np.abs(raw.foup_acc)) > 0.01
    assert np.max(np.abs(settled.foup_acc)) < 1e-3


def test_bound_never_worsens_with_more_force_or_stroke(sweep):
    """A bigger actuator's feasible set contains the smaller one's plans: the LP optimum cannot rise."""
    by_force = [sweep.bound_point(Actuator(force_n=f))["axes"]["x"]["peak"] for f in (1.0, 4.0, 16.0)]
    by_stroke = [sweep.bound_point(Actuator(force_n=16.0, stroke_m=s))["axes"]["x"]["peak"] for s in (0.002, 0.005)]
    assert by_force[0] > by_force[1] > by_force[2]
    assert by_stroke[0] >= by_stroke[1] - 1e-9 >= by_force[2] - 2e-9
    b = sweep.bound_point(Actuator(force_n=16.0, stroke_m=0.005))
    assert 0 < b["reduction_worst"] < 1 and b["axes"]["x"]["plan_stroke_peak_m"] <= 0.95 * 0.005 + 1e-9


def test_a_tiny_stroke_hits_the_end_stops_or_reduces_less(sweep):
    thesis = sweep.dobc_point(sizing.THESIS_ACTUATOR)
    tiny = sweep.dobc_point(Actuator(stroke_m=0.0015))
    assert thesis["end_stop_hits"] == 0 and thesis["foup_reduction_worst"] > 0.1
    assert tiny["end_stop_hits"] > 0 or tiny["foup_reduction_worst"] < thesis["foup_reduction_worst"] - 0.05
    assert thesis["stroke_peak_m"] < sizing.THESIS_ACTUATOR.stroke_m
    assert thesis["open_loop"] == sweep.dobc_point(Actuator(force_n=10.0))["open_loop"]  # force: no part open loop


def test_smallest_is_the_least_momentum_point_that_reaches_the_target():
    def row(f, s, m, red, hits):
        a = Actuator(force_n=f, stroke_m=s, moving_mass_kg=m)
        return {**sizing.describe(a), "foup_reduction_worst": red, "end_stop_hits": hits,
                "reaches_target": hits == 0 and red >= 0.7}

    rows = [row(66, 0.02, 2, 0.9, 0), row(33, 0.01, 1, 0.75, 0), row(10, 0.005, 0.5, 0.8, 3), row(20, 0.01, 1, 0.5, 0)]
    chosen, best = sizing.smallest(rows)
    assert (chosen["force_n"], chosen["foup_reduction_worst"]) == (33, 0.75)  # the 10 N point hit the stops
    chosen, best = sizing.smallest([r for r in rows if r["foup_reduction_worst"] < 0.85])
    assert chosen["force_n"] == 33
    chosen, best = sizing.smallest([rows[2], rows[3]])
    assert chosen is None and best["force_n"] == 20  # the best without an end-stop hit, not the 80 % that hit


@pytest.fixture(scope="module")
def short_csv(tmp_path_factory):
    """A 1 s current CSV for the X actuation VCA of foup_x (the scenario skips the ILC)."""
    dt = 1e-4
    cur = burst(int(1.0 / dt) + 1, dt)
    csv = tmp_path_factory.mktemp("sizing") / "current.csv"
    csv.write_text("time_s,current_x_A\n" + "\n".join(f"{k * dt:.6f},{v:.9f}" for k, v in enumerate(cur[:, 0])))
    return csv


def test_an_interrupted_sweep_keeps_the_finished_points_marked_partial(tmp_path, short_csv, monkeypatch):
    done = []
    original = sizing.Sweep.dobc_point

    def second_interrupts(self, act):
        if done:
            raise KeyboardInterrupt
        done.append(act)
        return original(self, act)

    monkeypatch.setattr(sizing.Sweep, "dobc_point", second_interrupts)
    out = tmp_path / "out"
    assert cli.main(["run", "actuator_sizing", "--scene", "foup_x", "--current", str(short_csv), "--grid",
                     "stroke_mm=5,11.2", "--quiet", "--out", str(out)]) == 130
    res = read_result(out / "results.json")
    assert res["partial"] is True and len(res["grid_points"]) == 1 and "interrupted" in res["stopped"]


def test_scenario_end_to_end_on_a_short_current(tmp_path, short_csv):
    """``oht-twin run actuator_sizing`` (in-process: the same entry point without a second interpreter)."""
    csv = short_csv
    out = tmp_path / "out"
    assert cli.main(["run", "actuator_sizing", "--scene", "foup_x", "--current", str(csv), "--grid", "force_n=4,33",
                     "--grid", "stroke_mm=1.5,11.2", "--quiet", "--out", str(out)]) == 0
    res = read_result(out / "results.json")
    assert res["partial"] is False and len(res["grid_points"]) == 4 and len(res["bounds"]) == 3
    for p in res["grid_points"]:
        assert p["momentum_ns"] == pytest.approx(np.sqrt(2 * p["stroke_m"] * p["moving_mass_kg"] * p["force_n"]))
    th = res["thesis_actuator"]
    assert th["changed"] == "thesis" and res["metrics"]["foup_acc_x"]["reduction"] == pytest.approx(
        th["reductions"]["foup_acc_x"])
    # no causal controller beats the bound on the thesis' VCA
    assert res["thesis_actuator_bound"]["reduction_worst"] > th["foup_reduction_worst"]
    force_cut = sorted((b for b in res["bounds"] if b["changed"] in ("thesis", "force_n")), key=lambda b: b["force_n"])
    assert force_cut[0]["axes"]["x"]["peak"] >= force_cut[1]["axes"]["x"]["peak"]
    # the choice is the grid's least-momentum point that reaches the target, or none where no point does
    reaching = [p for p in res["grid_points"] if p["reaches_target"]]
    chosen = res["smallest_reaching_target"]
    if reaching:
        assert chosen["momentum_ns"] == min(p["momentum_ns"] for p in reaching) and chosen["end_stop_hits"] == 0
    else:
        assert chosen is None
    assert (out / "actuator_sizing.png").stat().st_size > 0 and (out / "actuator_sizing_cuts.png").stat().st_size > 0
