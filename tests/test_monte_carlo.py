"""Monte Carlo over parameter uncertainty (twin/studies/monte_carlo.py, scenarios/monte_carlo.py).

Short disturbances (0.15-0.3 s of a 9 Hz burst at 10 kHz) and few draws: what is tested is the draw
bookkeeping, the batched runner's equality with ``twin.closed_loop.run`` and the independence of the
numbers from batching and workers, not the robustness itself (the scenario measures that).
"""
import importlib.util
import json
import re
from dataclasses import asdict

import mujoco
import numpy as np
import pytest

from conftest import ROOT, read_result
from sysid.csvio import current_csv_text
from sysid.plant import InputError
from twin.closed_loop import run
from twin.design.tuning import TWIN_TUNING
from twin.metrics import peaks
from twin.scenes import load_model
from twin.studies import monte_carlo as mc

SCENE = "foup_xy"


def _burst(n, dt=1e-4, amp_a=0.8):
    """A 9 Hz two-axis burst [A] (X, and Y at 0.6 x, 30 ms later): inside the actuator's authority."""
    t = np.arange(n) * dt
    c = amp_a * np.sin(2 * np.pi * 9 * t) * np.exp(-((t - 0.5 * n * dt) / (0.25 * n * dt)) ** 2)
    return np.column_stack([c, 0.6 * np.roll(c, 300)])


@pytest.fixture(scope="module")
def model():
    return load_model(SCENE, friction=True)


def _scenario():
    spec = importlib.util.spec_from_file_location("scenario_monte_carlo", ROOT / "scenarios" / "monte_carlo.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    return module


def test_draws_are_uniform_in_their_bounds_and_independent_of_how_they_are_made(model):
    els = mc.elements(model)
    groups = {e.group for e in els}
    assert groups == {"body_mass", "joint_stiffness", "joint_damping", "tendon_stiffness", "tendon_damping"}
    assert all(e.nominal != 0 for e in els)  # zeros (free joint, stinger tendons) are not scaled
    draws = mc.make_draws(model, 300, seed=3, spread=0.2, seeds=[0, 5, 7])
    f = np.array([d.factors for d in draws])
    assert f.min() >= 0.8 and f.max() < 1.2
    # uniform on [0.8, 1.2): mean 1, standard deviation 0.4 / sqrt(12) = 0.1155 (9900 samples: 1 % noise)
    assert f.mean() == pytest.approx(1.0, abs=0.005)
    assert f.std() == pytest.approx(0.4 / np.sqrt(12), rel=0.03)
    assert [d.disturbance_seed for d in draws[:4]] == [0, 5, 7, 0]  # balanced round robin
    # draw i depends on (seed, i) only: alone, or as SeedSequence(seed).spawn(n)[i]
    assert np.array_equal(mc.make_draw(model, 3, 17, 0.2, [0, 5, 7]).factors, draws[17].factors)
    child = np.random.SeedSequence(3).spawn(20)[17]
    assert np.array_equal(np.random.default_rng(child).uniform(0.8, 1.2, len(els)), draws[17].factors)
    assert not np.array_equal(mc.make_draw(model, 4, 17, 0.2, [0]).factors, draws[17].factors)
    narrow = np.array([d.factors for d in mc.make_draws(model, 50, seed=3, spread=0.05, seeds=[0])])
    assert narrow.min() >= 0.95 and narrow.max() < 1.05


def test_a_perturbed_plant_is_scaled_and_starts_at_its_own_rest(model):
    els = mc.elements(model)
    draw = mc.make_draw(model, 1, 0, 0.2, [0])
    m = mc.perturbed_model(model, draw.factors)
    for e, f in zip(els, draw.factors):
        if e.group == "body_mass":
            assert m.body_mass[e.id] == pytest.approx(f * e.nominal, rel=1e-12)
            assert np.allclose(m.body_inertia[e.id], f * model.body_inertia[e.id], rtol=1e-12)
        elif e.group == "joint_stiffness":
            assert m.jnt_stiffness[e.id] == pytest.approx(f * e.nominal, rel=1e-12)
        elif e.group == "tendon_damping":
            assert m.tendon_damping[e.id] == pytest.approx(f * e.nominal, rel=1e-12)
    assert m.body_subtreemass[0] == pytest.approx(sum(m.body_mass), rel=1e-12)  # mj_setConst ran
    # the new home is a static equilibrium of the perturbed plant (friction off: nothing sticks)
    still = mujoco.MjModel.from_xml_path(str(ROOT / "models" / "scene_foup_xy.xml"))
    still.body_mass[:], still.body_inertia[:] = m.body_mass, m.body_inertia
    still.jnt_stiffness[:], still.dof_damping[:] = m.jnt_stiffness, m.dof_damping
    still.tendon_stiffness[:], still.tendon_damping[:] = m.tendon_stiffness, m.tendon_damping
    mujoco.mj_setConst(still, mujoco.MjData(still))
    d = mujoco.MjData(still)
    d.qpos[:] = m.key_qpos[mujoco.mj_name2id(m, mujoco.mjtObj.mjOBJ_KEY, "home")]
    mujoco.mj_forward(still, d)
    assert np.max(np.abs(d.qacc)) < 1e-6
    # 20 % heavier or lighter parts move the rest by um, not mm
    assert np.max(np.abs(d.qpos - model.key_qpos[0])) < 1e-3
    # factors all 1: the scene itself
    same = mc.perturbed_model(model, np.ones(len(els)))
    assert np.array_equal(same.body_mass, model.body_mass) and np.array_equal(same.key_qpos, model.key_qpos)


def test_the_batch_runner_reproduces_closed_loop_run_exactly(model):
    """The batch runner runs each draw's loops as closed_loop.run does, on threads: the peaks must be equal to a
    single run's, not merely close, and equal to the law stepped from Python (``compiled=False``), which the
    compiled one matches bit for bit (tests/test_controllers.py)."""
    cur = _burst(2000)
    study = mc.Study(SCENE, "xy", {0: cur}, nthread=2)
    draws = mc.nominal_draws(model, [0]) + [mc.make_draw(model, 2, 0, 0.2, [0])]
    rows = mc.run_batch(study, draws)
    # the nominal closed loop against the scenarios' runner (compiled law); the rest against the same loop
    # with the law stepped from Python (``compiled=False``, equal to the compiled one; a compile costs ~3 s)
    for d, row, compiled in zip(draws, rows, (True, False)):
        m = mc.perturbed_model(model, d.factors)
        ol = run(m, cur, None, axes="xy", compiled=False)
        cl = run(m, cur, study.controller(), axes="xy", compiled=compiled)
        assert row["diverged"] is None
        assert row["open_loop"] == peaks(ol) and row["closed_loop"] == peaks(cl)
        assert row["end_stop_hits"] == cl.end_stop_hits
        assert row["saturation_fraction"] == cl.saturation_fraction
        assert row["clamp_impacts"] == {"open_loop": ol.clamp_impacts, "closed_loop": cl.clamp_impacts}
    assert rows[0]["reductions"] != rows[1]["reductions"]  # the perturbation changes the outcome


def test_the_batch_runner_runs_the_shaped_dobc_like_closed_loop_run(model):
    """``controller_name="shaped_dobc"``: the batch runner gives the peaks the shaped DOBC's law stepped from
    Python gives (to 1e-9: the compiled filter sums in another order)."""
    cur = _burst(2000)
    study = mc.Study(SCENE, "xy", {0: cur}, nthread=2, controller_name="shaped_dobc")
    draws = [mc.make_draw(model, 3, 0, 0.2, [0]), mc.make_draw(model, 3, 1, 0.2, [0])]
    rows = mc.run_batch(study, draws)
    for d, row in zip(draws, rows):
        cl = run(mc.perturbed_model(model, d.factors), cur, study.controller(), axes="xy", compiled=False)
        assert row["diverged"] is None and row["end_stop_hits"] == cl.end_stop_hits
        for k, v in peaks(cl).items():
            assert row["closed_loop"][k] == pytest.approx(v, rel=1e-9), k
    with pytest.raises(ValueError, match="dobc or shaped_dobc"):
        mc.Study(SCENE, "xy", {0: cur}, controller_name="pid").controller()


def test_results_do_not_depend_on_batch_size_or_workers(model):
    from distributed import Client, LocalCluster

    study = mc.Study(SCENE, "xy", {0: _burst(1000), 5: _burst(1000, amp_a=0.5)}, nthread=1)
    draws = mc.make_draws(model, 3, seed=11, spread=0.2, seeds=[0, 5])
    one, _ = mc.run_draws(study, draws, batch_size=1, progress=False)
    three, _ = mc.run_draws(study, draws, batch_size=3, progress=False)
    # in-process workers talk over inproc:// (no socket at all), dashboard off
    with LocalCluster(n_workers=2, threads_per_worker=1, processes=False, dashboard_address=None) as cluster, \
            Client(cluster) as client:
        two, _ = mc.run_draws(study, draws, batch_size=2, client=client, progress=False)
    assert one == three == two  # every number of every draw, bit for bit
    assert [r["index"] for r in two] == [0, 1, 2]
    assert len({json.dumps(r["reductions"]) for r in one}) == 3  # three different plants


def test_scenario_writes_distribution_worst_case_and_nominal(tmp_path, capsys):
    csv = tmp_path / "cur.csv"
    cur = _burst(10001)  # a current CSV must last 1 s; 0.2 s of it are played
    csv.write_text(current_csv_text(np.arange(len(cur)) * 1e-4, cur))
    out = tmp_path / "mc"
    assert _scenario().main(["--current", str(csv), "--duration", "0.2", "--draws", "3", "--batch", "2", "--quiet",
                             "--out", str(out)]) == 0
    res = read_result(out / "results.json")
    assert res["partial"] is False and len(res["per_draw"]) == 3 and (out / "monte_carlo.png").exists()
    assert res["tuning"] == asdict(TWIN_TUNING) and res["controller"].startswith("twin DOBC")  # the default's
    s = res["summary"]
    for sig, d in s["reductions"].items():
        values = [r["reductions"][sig] for r in res["per_draw"]]
        assert d["min"] == min(values) and d["min"] <= d["p5"] <= d["p50"] <= d["p95"] <= d["max"]
    worst = s["worst"]
    assert worst["score"] == min(min(r["reductions"].values()) for r in res["per_draw"])
    assert len(worst["factors"]) == len(res["parameters"])
    for k in ("open_loop", "closed_loop"):  # draws whose FOUP reached its clamp's ends
        assert s["n_on_clamp_ends"][k] == sum(r["clamp_impacts"][k] > 0 for r in res["per_draw"])
    nom = res["nominal_runs"][0]
    assert res["metrics"]["hand_unit_x"]["reduction"] == nom["reductions"]["hand_unit_x"]
    assert nom["parameters"]["factor_min"] == nom["parameters"]["factor_max"] == 1.0
    printed = capsys.readouterr().out
    # the console shows each reduction r as the signed change -100 r (negative: the peak got smaller)
    assert f"worst peak change {-100 * worst['score']:+.1f} %" in printed
    p5 = -100 * s["reductions"]["hand_unit_x"]["p95"]  # the change's p5 is the reduction's p95, sign turned
    assert re.search(rf"^hand_unit_x +\S+ % +{p5:+.1f} %", printed, re.M)


@pytest.mark.parametrize("argv, why", [
    (["--spread", "1.5"], "--spread"), (["--spread", "0"], "--spread"), (["--draws", "0"], "--draws"),
    (["--batch", "0"], "--batch"), (["--seeds", "a,b"], "--seeds"),
    (["--scene", "foup_x", "--controller", "shaped_dobc"], "--controller shaped_dobc: its shipped filter is for foup_xy"),
    (["--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "0.5"], "cannot reach"),
    (["--scheduler", "tcp://127.0.0.1:9", "--connect-timeout", "nan"], "--connect-timeout nan s must be"),
    (["--scheduler", "tcp://127.0.0.1:9", "--connect-timeout=-1"], "--connect-timeout -1 s must be"),
])
def test_bad_input_is_refused_before_any_work(tmp_path, argv, why):
    out = tmp_path / "x"
    with pytest.raises(InputError, match=why) as exc:
        _scenario().main([*argv, "--out", str(out)])
    assert "\n" not in str(exc.value)
    assert not out.exists()


def test_a_cluster_without_the_cluster_extra_is_refused_with_the_install_hint(tmp_path, monkeypatch):
    """With ``distributed`` not importable (the ``cluster`` extra not installed), ``--workers`` is refused in
    one line naming the extra, before the scene is loaded or a folder written; in-process runs need no dask."""
    import builtins

    real_import = builtins.__import__

    def no_distributed(name, *args, **kwargs):
        if name.split(".")[0] in ("distributed", "dask"):
            raise ImportError(f"No module named {name!r}")
        return real_import(name, *args, **kwargs)

    monkeypatch.setattr(builtins, "__import__", no_distributed)
    out = tmp_path / "x"
    with pytest.raises(InputError, match=r'pip install -e "\.\[cluster\]"') as exc:
        _scenario().main(["--workers", "2", "--out", str(out)])
    assert "\n" not in str(exc.value)
    assert not out.exists()
    assert mc.connect() == (None, None)


def test_the_table_says_its_nominal_column_is_a_mean_over_the_disturbance_seeds(capsys):
    """With two disturbance seeds the nominal column is the mean of their nominal runs (-29.6 and -38.3 % here:
    -34.0 %), which the header says; with one it is that run's, said plainly."""
    pct = {"p95": 0.4, "p50": 0.3, "p25": 0.25, "p5": 0.2, "min": 0.1}
    summ = {"reductions": {"hand_unit_x": pct}, "nominal_reductions": {"0": {"hand_unit_x": 0.296},
                                                                        "5": {"hand_unit_x": 0.383}}}
    mc.print_table(summ)
    out = capsys.readouterr().out
    assert "nominal: the mean of the 2 disturbance seeds' nominal runs" in out and "-34.0 %" in out
    mc.print_table({**summ, "nominal_reductions": {"0": {"hand_unit_x": 0.296}}})
    out = capsys.readouterr().out
    assert "mean of" not in out and "-29.6 %" in out
