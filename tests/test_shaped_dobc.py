"""The shaped DOBC (controllers.shaped_dobc) and its LP training on the twin (twin.design.shaping)."""
import json
from dataclasses import replace

import numpy as np
import pytest

from conftest import read_result, run_cli
from controllers.constants import CONTROL_FORCE_CONSTANT_N_PER_A
from controllers.dobc import DoublePI, state_space
from controllers.lumped_model import lumped_ss
from controllers.shaped_dobc import CancellationFilter, laguerre_network
from controllers.stability import closed_loop
from foreign_references import impact_current
from sysid.csvio import current_csv_text, reference_csv_text
from sysid.plant import InputError
from sysid.reference import oht_reference
from twin.actuator import Actuator, resized, scene_actuator
from twin.clamp_stroke import apply_stop
from twin.closed_loop import run
from twin.design import filters, shaping
from twin.design.filters import SHIPPED_FILTER, read_filter
from twin.design.shaping import SHAPING_SEEDS, STROKE_SHARE, FeedforwardResponse
from twin.design.tuning import SHAPED_TUNING, twin_dobc, twin_shaped_dobc
from twin.disturbance import plan_disturbance
from twin.parameters import lumped_parameters
from twin.scenes import home_qpos, load_model
from twin.studies import judge_shaped_dobc

DT = 1e-4


def _impulse_states(A, b, n):
    x, out = np.zeros(len(b)), []
    for k in range(n):
        out.append(x.copy())
        x = A @ x + b * (1.0 if k == 0 else 0.0)
    return np.array(out)


def test_laguerre_impulse_responses_are_orthonormal():
    """Discrete Laguerre functions are an orthonormal set: sum_k l_i[k] l_j[k] = delta_ij."""
    A, b = laguerre_network(8, 0.97)
    L = _impulse_states(A, b, 20000)
    assert L.T @ L == pytest.approx(np.eye(8), abs=1e-9)


def test_basis_signals_equal_the_state_recursion():
    """The filter's lfilter basis (what the LP trains on) is the controller's own state recursion."""
    f = CancellationFilter(np.zeros((1, 1 + 6 + 3)), (8.0, 30.0), (6, 3), DT)
    A, b = f.network()
    u = np.random.default_rng(1).standard_normal(3000)
    x, rows = np.zeros(len(b)), []
    for uk in u:
        rows.append(x.copy())
        x = A @ x + b * uk
    assert f.basis_signals(u) == pytest.approx(np.column_stack([u, np.array(rows)]), abs=1e-12)


def test_filter_frequency_response_dc_and_direct_term():
    """W(1) = theta_0 + theta . (I - A)^-1 b; a filter with only theta_0 is flat at theta_0."""
    theta = np.zeros((2, 1 + 10))
    theta[0, 0], theta[1, 0], theta[1, 3] = 0.6, 0.2, 0.5
    f = CancellationFilter(theta, (8.0,), (10,), DT)
    A, b = f.network()
    w = f.frequency_response(np.array([0.0, 5.0, 50.0]))
    assert w[0] == pytest.approx([0.6] * 3, abs=1e-12)
    assert w[1, 0] == pytest.approx(0.2 + 0.5 * np.linalg.solve(np.eye(10) - A, b)[2], rel=1e-9)


@pytest.mark.parametrize("kw, match", [(dict(theta=np.zeros((1, 7))), "shape"),
                                       (dict(pole_hz=(6000.0,)), "Nyquist"),
                                       (dict(sizes=(0,)), "size")])
def test_bad_filter_is_refused(kw, match):
    args = dict(theta=np.zeros((1, 1 + 4)), pole_hz=(8.0,), sizes=(4,), dt_s=DT)
    args.update(kw)
    with pytest.raises(ValueError, match=match):
        CancellationFilter(**args)


def test_shaped_dobc_with_unit_filter_is_the_dobc_at_gain_one():
    """W = 1 is the DOBC with the observer at gain 1: the same linear law. (W = g is not the DOBC at gain g:
    the DOBC's free gain scales the observer's measurement path only, the previous effort is still
    subtracted whole.)"""
    model = load_model("foup_x")
    f = CancellationFilter(np.array([[1.0] + [0.0] * 4]), (8.0,), (4,), DT)
    shaped = twin_shaped_dobc(model, "x", f)
    plain = twin_dobc(model, "x", tuning=replace(SHAPED_TUNING, observer_gain=1.0))
    As, Bs, Cs, Ds = state_space(shaped)
    Ap, Bp, Cp, Dp = state_space(plain)
    # same outputs for the same input sequence (the shaped one has 4 extra, unused states)
    u = np.random.default_rng(0).standard_normal((400, 2)) * 1e-5
    xs, xp, ys, yp = np.zeros(len(As)), np.zeros(len(Ap)), [], []
    for uk in u:
        ys.append(Cs @ xs + Ds @ uk)
        yp.append(Cp @ xp + Dp @ uk)
        xs, xp = As @ xs + Bs @ uk, Ap @ xp + Bp @ uk
    assert np.array(ys) == pytest.approx(np.array(yp), rel=1e-9, abs=1e-12)


def test_feedforward_response_matches_the_frictionless_twin():
    """The LP's linear model (twin linearization + the PD centring, one sample late) against MuJoCo with the
    bearing friction off and the same centring law: the response to a small feed-forward current (run with
    it minus run without it: the home pose's ~0.1 mm magnet offset kicks the centring the same way in both)
    has the same FOUP acceleration, stroke and coil current to 2 % of their peaks."""
    model = load_model("foup_x", friction=False)
    gains = SHAPED_TUNING.gains(0.0)
    t = np.arange(6000) * DT

    class Feedforward(DoublePI):
        def __init__(self, ff):
            self.ff = ff
            super().__init__(DT, 1, gains)

        def step(self, x_hu, x_mm):
            i = self.pi_current(x_hu, x_mm) + self.ff[self.k]
            self.k += 1
            return i

        def reset(self, batch=1):
            super().reset(batch)
            self.k = 0

    ff = 0.3 * np.sin(2 * np.pi * 7.0 * t) * np.exp(-t / 0.2)
    runs = [run(model, np.zeros((len(t), 1)), Feedforward(f), axes="x", quantize=False, compiled=False)
            for f in (ff, 0 * ff)]
    y = FeedforwardResponse(model, "x", gains).simulate(ff[:, None, None])[:, :, 0]
    for col, name in ((0, "foup_acc"), (1, "moving_mass"), (2, "control_current")):
        twin_sig = getattr(runs[0], name)[:, 0] - getattr(runs[1], name)[:, 0]
        err = np.max(np.abs(y[:, col] - twin_sig))  # log row k and model output k: the state at k
        assert err < 0.02 * np.max(np.abs(twin_sig)), (name, err)


@pytest.fixture(scope="module")
def short_training():
    """One short training reference: a decaying 7 Hz ring plus a slow sway, on foup_x with an unlimited clamp
    stroke. The LP plans for a linear plant; this reference swings the hand unit 1.12 mm, past where the FOUP
    meets its clamp ends, and there the LP's plan is void (measured with the ends on: open-loop FOUP 5.2 instead
    of 0.80 m/s^2; FOUP peak change vs open loop: LP prediction +204 %, twin +180 %)."""
    model = load_model("foup_x")
    apply_stop(model, None)
    t = np.arange(int(1.2 / DT)) * DT
    cur = (0.8 * np.sin(2 * np.pi * 7.0 * t) * np.exp(-(t - 0.2).clip(0) / 0.25) * (t > 0.2)
           + 0.25 * np.sin(2 * np.pi * 2.5 * t))[:, None]
    tr = shaping.train(model, {"ring": cur}, axes="x", sizes=(8,), iterations=1, progress=False)
    return model, cur, tr


def test_training_beats_theta_zero_and_keeps_its_limits(short_training):
    """The LP's filter: a large FOUP reduction on its own reference, the LP's prediction borne out by the
    twin within a few points, inside the stroke it planned for (plus the margin to the protection). The LP
    plans a linear law, so its prediction is checked with the authority gain off; the shipped controller backs
    off where the plan takes the magnet past 60 % of the stroke and keeps less (measured 0.48 against 0.59)."""
    model, cur, tr = short_training
    hist = tr.history
    assert hist[0]["twin_reduction_before"]["ring"][0] < 0.1  # theta = 0: the centring alone does little
    predicted = hist[-1]["lp_predicted_reduction"]
    open_peak = np.abs(run(model, cur, None, axes="x").foup_acc).max()
    r = run(model, cur, twin_shaped_dobc(model, "x", tr.shaping, authority=None), axes="x")
    reduction = 1 - np.abs(r.foup_acc).max() / open_peak
    assert reduction > 0.5
    assert reduction == pytest.approx(predicted, abs=0.06)
    assert r.end_stop_hits == 0
    assert np.abs(r.moving_mass).max() < (STROKE_SHARE + 0.05) * scene_actuator(model)["stroke_m"]
    shipped = run(model, cur, twin_shaped_dobc(model, "x", tr.shaping), axes="x")
    assert 1 - np.abs(shipped.foup_acc).max() / open_peak > 0.44
    assert shipped.end_stop_hits == 0


def test_lp_optimum_is_no_worse_than_a_plain_gain(short_training):
    """The LP minimises over all filters of the family; W = theta_0 (a plain DOBC gain) is one of them, so
    wherever such a point is feasible its predicted worst peak is at least the optimum."""
    model, cur, tr = short_training
    act = scene_actuator(model)
    resp = shaping.FeedforwardResponse(model, "x", SHAPED_TUNING.gains(0.0))
    f0 = tr.shaping
    make = lambda th: twin_shaped_dobc(model, "x", CancellationFilter(th, f0.pole_hz, f0.sizes, DT))  # noqa: E731
    open_peak = np.abs(run(model, cur, None, axes="x").foup_acc).max(axis=0)
    bl = shaping.block(model, cur, make, f0.theta, resp, open_peak)
    sol = shaping.solve([bl], act["stroke_m"], act["current_limit_a"])
    Rf = bl.R.reshape(len(bl.R), 3, -1)
    for g in (0.1, 0.2, 0.3):
        th = np.zeros_like(f0.theta)
        th[0, 0] = g
        y = bl.y + np.einsum("kon,n->ko", Rf, (th - bl.theta).reshape(-1))
        feasible = (np.abs(y[:, 1]).max() <= shaping.STROKE_SHARE * act["stroke_m"]
                    and np.abs(y[:, 2]).max() <= shaping.CURRENT_SHARE * act["current_limit_a"])
        if feasible:
            assert np.abs(y[:, 0]).max() / open_peak[0] >= sol.predicted_peak_share - 1e-9


def test_preview_can_only_help(short_training):
    """The family with the estimate also known ahead contains the causal family: its LP optimum is at least
    the causal one, and it grows with the preview."""
    model, cur, tr = short_training
    st = shaping.preview_study(model, {"ring": cur}, tr.shaping, axes="x", previews_s=(0.01, 0.05), progress=False)
    v = st["lp_worst_reduction_by_preview_ms"]
    assert v["0"] <= v["10"] + 1e-9 <= v["50"] + 2e-9
    assert v["50"] > v["0"]


def test_filter_file_round_trip_and_bad_file(tmp_path, short_training):
    _, _, tr = short_training
    path = filters.write_filter(tmp_path / "f.json", tr.shaping, {"note": "test"})
    back = filters.read_filter(path)
    assert np.array_equal(back.theta, tr.shaping.theta) and back.sizes == tr.shaping.sizes
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({"filter": {"theta": [[1.0]], "pole_hz": [8.0]}}))
    with pytest.raises(InputError, match="bad.json.*lacks"):
        filters.read_filter(bad)
    with pytest.raises(InputError, match="no such"):
        filters.read_filter(tmp_path / "missing.json")


def test_shipped_filter_is_stable_on_the_lumped_model():
    """Each axis' linear law of the shipped shaped DOBC is stable with the scene's lumped model."""
    model = load_model("foup_xy")
    shaped = twin_shaped_dobc(model, "xy")
    assert read_filter(SHIPPED_FILTER).n_axes == 2
    plant = lumped_ss(lumped_parameters(model, "x", home_qpos(model)))[[0, 1], [1]]
    for i in range(2):
        assert closed_loop(plant, shaped.axis(i), CONTROL_FORCE_CONSTANT_N_PER_A).stable


#: worst-axis FOUP peak, shaped DOBC minus twin DOBC (closed / open), measured on foup_xy with friction, on
#: 2 s joint-rings references (learnt by ILC) and 2 s played impact currents
MEASURED_SHAPED_MINUS_DOBC = {"joint-rings": {20: +0.034, 21: +0.062, 22: -0.022, 23: -0.103, 24: -0.015},
                              "impacts": {10: +0.210, 11: -0.363, 12: +0.077, 13: +0.102, 14: +0.010}}


@pytest.mark.slow
def test_shipped_filter_on_ten_unseen_inputs_matches_the_dobc_on_joint_rings_and_loses_on_played_impacts(tmp_path):
    """The shipped filter against the twin DOBC on inputs neither it nor the choice of its training recipe saw
    (trained on seeds 100-106, the recipe picked on 0-9): five 2 s joint-rings references (seeds 20-24, learnt
    by ILC here) and five 2 s played impact currents written apart from the project (seeds 10-14). Measured
    (MEASURED_SHAPED_MINUS_DOBC): on joint-rings better on 3 of 5, median -0.015; on the impacts worse on 4 of 5,
    median +0.077, at most +0.21. Neither hits an end stop. Held: the joint-rings median within +-0.05, the
    impacts' median above +0.02, no input worse than +0.3."""
    assert not set(MEASURED_SHAPED_MINUS_DOBC["joint-rings"]) & set(SHAPING_SEEDS)
    model = load_model("foup_xy", friction=True)
    inputs = {}
    for s in MEASURED_SHAPED_MINUS_DOBC["joint-rings"]:
        path = tmp_path / f"joint_rings_{s}.csv"
        path.write_text(reference_csv_text(*oht_reference(s, duration_s=2.0)))
        inputs["joint-rings", s] = plan_disturbance("foup_xy", reference_csv=path).realize(progress=False).current_a
    inputs.update({("impacts", s): impact_current(s, duration_s=2.0)[1] for s in MEASURED_SHAPED_MINUS_DOBC["impacts"]})
    diff = {"joint-rings": [], "impacts": []}
    for (kind, _), cur in inputs.items():
        open_peak = np.abs(run(model, cur, None, axes="xy").foup_acc).max(axis=0)
        d = run(model, cur, twin_dobc(model, "xy"), axes="xy")
        s = run(model, cur, twin_shaped_dobc(model, "xy"), axes="xy")
        assert d.end_stop_hits == 0 and s.end_stop_hits == 0
        worst = lambda r: np.max(np.abs(r.foup_acc).max(axis=0) / open_peak)  # noqa: E731
        diff[kind].append(worst(s) - worst(d))
    assert abs(np.median(diff["joint-rings"])) < 0.05
    assert np.median(diff["impacts"]) > 0.02
    assert max(diff["joint-rings"] + diff["impacts"]) < 0.3


@pytest.mark.slow
def test_scenario_trains_on_one_current_and_judges_on_another(tmp_path, capfd):
    """Trained on an 8 Hz ring, judged on a 10 Hz one it never saw (``--current``): the judged run is the
    other current's, and the shaped DOBC cuts its FOUP peak there too (measured −75 %; held at −70 %)."""
    dt = DT
    t = np.arange(int(1.2 / dt)) * dt
    train, judge = tmp_path / "train.csv", tmp_path / "judge.csv"
    train.write_text(current_csv_text(t, 0.6 * np.sin(2 * np.pi * 8.0 * t) * np.exp(-t / 0.25)))
    judge.write_text(current_csv_text(t, 0.5 * np.sin(2 * np.pi * 10.0 * t) * np.exp(-t / 0.3)))
    out = tmp_path / "out"
    proc = run_cli(capfd, "run", "train_shaped_dobc", "--scene", "foup_x", "--train-current", str(train), "--current", str(judge), "--test-seeds", "", "--iterations", "0", "--sizes", "6", "--quiet", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    res = read_result(out / "results.json")
    assert res["main_controller"] == "shaped_dobc" and set(res["runs"]) == {"open_loop", "dobc", "shaped_dobc"}
    judged = res["judged"]["references"]
    assert judged[str(judge)]["trained_on"] is False and judged[str(train)]["trained_on"] is True
    assert res["metrics"]["foup_acc_x"]["reduction"] > 0.70
    assert len(res["iterations"]) == 1 and (out / "shaped_dobc_filter.json").exists()
    assert (out / "train_shaped_dobc.png").stat().st_size > 0
    # the file says which control VCA it was trained for: foup_x's, the thesis' (11.2 mm, 33 N / 6.8 N/A, 1 kg)
    assert filters.filter_actuator(out / "shaped_dobc_filter.json") == pytest.approx(
        {"stroke_m": 11.2e-3, "current_limit_a": 33.0 / 6.8, "moving_mass_kg": 1.0})


@pytest.mark.parametrize("args, match", [(["--sizes", "0"], "--sizes"), (["--stroke-share", "1.5"], "--stroke-share"),
                                         (["--test-seeds", "a"], "--test-seeds"), (["--iterations", "-1"], "--iterations"),
                                         (["--preview-ms", "900"], "--preview-ms"),
                                         (["--force-n", "0"], "--force-n"), (["--stroke-mm", "-3"], "stroke_m")])
def test_scenario_refuses_bad_input_before_work(tmp_path, args, match, capfd):
    out = tmp_path / "out"
    proc = run_cli(capfd, "run", "train_shaped_dobc", *args, "--out", str(out))
    assert proc.returncode == 2 and match in proc.stderr
    assert not out.exists()


def test_scenario_reads_every_training_current_after_one_flag_before_work(tmp_path, capfd):
    """``--train-current A B``: both files are read before any run, so the missing second one is named."""
    t = np.arange(int(1.2 / DT)) * DT
    first = tmp_path / "first.csv"
    first.write_text(current_csv_text(t, 0.1 * np.sin(2 * np.pi * 8.0 * t)))
    out = tmp_path / "out"
    proc = run_cli(capfd, "run", "train_shaped_dobc", "--scene", "foup_x", "--train-current", str(first),
                   str(tmp_path / "second.csv"), "--out", str(out))
    assert proc.returncode == 2 and "second.csv: cannot read current CSV" in proc.stderr
    assert not out.exists()


def test_training_refuses_a_scene_without_foup_before_any_run():
    with pytest.raises(InputError, match="FOUP"):
        shaping.train(load_model("hand_unit_x"), {"a": np.zeros((100, 1))}, axes="x", progress=False)
    with pytest.raises(InputError, match="worst_weight"):
        shaping.train(load_model("foup_x"), {"a": np.zeros((100, 1))}, axes="x", worst_weight=2.0, progress=False)


def _decaying_currents(tmp_path, freqs_hz):
    """Two-axis disturbance current CSVs: a decaying sine per file (X at f, Y at 1.3 f)."""
    t = np.arange(int(1.2 / DT)) * DT
    paths = []
    for f in freqs_hz:
        cur = np.column_stack([0.6 * np.sin(2 * np.pi * f * t), 0.4 * np.sin(2 * np.pi * 1.3 * f * t)]) \
            * np.exp(-t / 0.25)[:, None]
        paths.append(tmp_path / f"current_{f:g}hz.csv")
        paths[-1].write_text(current_csv_text(t, cur))
    return paths


@pytest.mark.slow
def test_judge_scenario_summarises_the_references_it_was_not_trained_on(tmp_path, capfd):
    """The summary is the per-reference table's own worst / median / goal count / hits; a reference the
    filter file names as its training is reported as trained and left out of the summary."""
    main, other, seen = _decaying_currents(tmp_path, (8.0, 11.0, 9.5))
    meta = json.loads(filters.SHIPPED_FILTER.read_text())
    meta["training"] = [str(seen)]
    filt = tmp_path / "filter.json"
    filt.write_text(json.dumps(meta))
    out = tmp_path / "out"
    proc = run_cli(capfd, "run", "judge_shaped_dobc", "--filter", str(filt), "--current", str(main), "--test-current", str(other), "--test-current", str(seen), "--test-seeds", "", "--quiet", "--out", str(out))
    assert proc.returncode == 0, proc.stderr
    res = read_result(out / "results.json")
    assert res["main_controller"] == "shaped_dobc" and set(res["runs"]) == {"open_loop", "dobc", "shaped_dobc"}
    refs = res["judged"]["references"]
    assert len(refs) == 3 and refs[str(seen)]["trained_on"] and "dobc" not in refs[str(seen)]
    unseen = [e for e in refs.values() if not e["trained_on"]]
    for label in ("dobc", "shaped_dobc"):
        sm = res["judged"]["summary"][label]
        worst_axis = [min(e[label]["reduction"].values()) for e in unseen]
        assert sm["references"] == 2 and sm["worst"] == pytest.approx(min(worst_axis))
        assert sm["median"] == pytest.approx(np.median(worst_axis))
        assert sm["meeting_goal"] == sum(w >= 0.6 for w in worst_axis)
        assert sm["end_stop_hits"] == sum(e[label]["end_stop_hits"] for e in unseen)
        assert sm["stroke_peak_m"] <= 11.2e-3 + 1e-9  # the end stop
    assert res["judged"]["worst_untrained"]["shaped_dobc"] == pytest.approx(res["judged"]["summary"]["shaped_dobc"]["worst"])
    # each reference's open-loop clamp travel on both axes, and the count of unseen ones past the gap
    assert all(set(e["open_loop_clamp"]) == {"x", "y"} for e in refs.values())
    past = sum(any(m["clamp_travel_peak_m"] >= m["clamp_gap_m"] for m in e["open_loop_clamp"].values()) for e in unseen)
    assert res["judged"]["open_loop_on_clamp_ends_untrained"] == past
    assert (out / "judge_shaped_dobc.png").stat().st_size > 0


@pytest.mark.parametrize("args, match", [(["--test-seeds", "5-2"], "--test-seeds"),
                                         (["--test-seeds", "", "--test-current", "missing.csv"], "missing.csv"),
                                         (["--scene", "hand_unit_x"], "FOUP"),
                                         (["--scene", "foup_x"], "--filter"),
                                         (["--stroke-mm", "16.8"], "trained for 11.2 mm stroke")])
def test_judge_scenario_refuses_bad_input_before_work(tmp_path, args, match, capfd, monkeypatch):
    """A bad seed range, a missing CSV, a scene without FOUP, the two-axis shipped filter on the one-axis
    scene, the shipped filter (thesis' VCA) on a longer stroke: one line, nothing written."""
    monkeypatch.chdir(tmp_path)  # the missing CSV is named relative to where the user stands
    out = tmp_path / "out"
    proc = run_cli(capfd, "run", "judge_shaped_dobc", *args, "--out", out)
    assert proc.returncode == 2 and match in proc.stderr and "\n" not in proc.stderr.strip()
    assert not out.exists()


def test_judging_only_training_references_has_no_summary_and_still_draws():
    judgement = {"references": {"seed 100": {"trained_on": True, "shaped_dobc": {
        "reduction": {"x": 0.5, "y": 0.5}, "end_stop_hits": 0, "stroke_peak_m": {"x": 0.005, "y": 0.005}}}},
        "summary": None}
    judge_shaped_dobc.print_summary(judgement)
    assert judge_shaped_dobc.judgement_figure(judgement) is not None
    fig = judge_shaped_dobc.judgement_figure(judgement, {"stroke_m": 16.8e-3, "current_limit_a": 33 / 6.8,
                                                         "moving_mass_kg": 1.0})
    assert "16.8 mm stroke" in fig._suptitle.get_text()


def test_a_filter_is_refused_on_another_actuator_than_it_was_trained_for(tmp_path):
    """The shipped filter records the thesis' VCA (11.2 mm half-stroke, 33 N at 6.8 N/A, 1 kg); on that scene
    it fits, on the same scene with a 16.8 mm stroke, a 50 N coil or a 2 kg magnet it is refused in one line."""
    model = load_model("foup_xy")
    filt = filters.read_filter(filters.SHIPPED_FILTER)
    trained_for = filters.filter_actuator(filters.SHIPPED_FILTER)
    assert trained_for == pytest.approx({"stroke_m": 11.2e-3, "current_limit_a": 33.0 / 6.8, "moving_mass_kg": 1.0})
    assert resized(model, Actuator()) is model  # the thesis' VCA: the scene as it is
    filters.require_fit(filt, model, "xy", "--filter F", trained_for)
    for other in (Actuator(stroke_m=16.8e-3), Actuator(force_n=50.0), Actuator(moving_mass_kg=2.0)):
        sized = resized(model, other)
        assert sized is not model
        with pytest.raises(InputError, match="trained for 11.2 mm stroke") as err:
            filters.require_fit(filt, sized, "xy", "--filter F", trained_for)
        assert "\n" not in str(err.value)
    bad = tmp_path / "bad.json"
    bad.write_text(json.dumps({**json.loads(filters.SHIPPED_FILTER.read_text()), "actuator": {"stroke_m": -1}}))
    with pytest.raises(InputError, match="actuator entry"):
        filters.filter_actuator(bad)
