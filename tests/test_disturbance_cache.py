"""twin.disturbance_cache: a cached ILC current is the ILC's own current, bit for bit, and only for the same inputs.

A short acceleration reference (1 s, the shortest a reference CSV may be; a 5 Hz burst) on ``hand_unit_x``
keeps each ILC to ~1 s.
"""
from dataclasses import replace

import numpy as np
import pytest

from conftest import run_cli
from sysid.csvio import reference_csv_text
from twin import disturbance
from twin import disturbance_cache as dc
from twin import learn_disturbance as ld
from twin.errors import InputError


@pytest.fixture
def reference(tmp_path):
    t = np.arange(0, 1.001, 1e-3)
    acc = 0.5 * np.sin(2 * np.pi * 5 * t) * np.hanning(len(t))
    path = tmp_path / "ref.csv"
    path.write_text(reference_csv_text(t, acc[:, None]))
    return path


@pytest.fixture
def cache(tmp_path, monkeypatch):
    folder = tmp_path / "cache"
    monkeypatch.setenv(dc.ENV, str(folder))
    return folder


def _no_ilc(*a, **k):
    raise AssertionError("the ILC ran although its current was cached")


@pytest.mark.slow
def test_a_cached_current_is_the_ilcs_current_bit_for_bit(reference, cache, monkeypatch):
    """Read back, the current is the one learnt to the bit; so is the record's check, which the ILC's own replay
    gave when it was learnt and a replay of the cached current gives after."""
    fresh = ld.run_ilc(ld.prepare_ilc("hand_unit_x", reference), progress=False)["result"].current_a
    first = disturbance.plan_disturbance("hand_unit_x", reference_csv=reference).realize()
    assert len(list(cache.glob("ilc-*.npz"))) == 1 and not list(cache.glob(".tmp-*"))
    monkeypatch.setattr(ld, "run_ilc", _no_ilc)
    again = disturbance.plan_disturbance("hand_unit_x", reference_csv=reference).realize()
    assert first.current_a.tobytes() == fresh.tobytes() and again.current_a.tobytes() == fresh.tobytes()
    assert again.replay == first.replay and first.replay["open_loop_replay"]["x"]["nrmse_1_30hz"] > 0


def test_what_the_ilc_command_learnt_a_scenario_on_the_same_record_reads_back(reference, cache, capfd, monkeypatch,
                                                                               tmp_path):
    """``oht-twin ilc`` then a scenario on the same record: the scenario does not learn it again."""
    proc = run_cli(capfd, "ilc", "hand_unit_x", "--reference-acc", reference, "--quiet", "--out", tmp_path / "ilc")
    assert proc.returncode == 0, proc.stderr
    assert len(list(cache.glob("ilc-*.npz"))) == 1
    written = np.loadtxt(tmp_path / "ilc" / "current.csv", delimiter=",", skiprows=1, ndmin=2)[:, 1:]
    monkeypatch.setattr(ld, "run_ilc", _no_ilc)
    again = disturbance.plan_disturbance("hand_unit_x", reference_csv=reference).realize()
    np.testing.assert_allclose(again.current_a, written, rtol=1e-8, atol=1e-12)  # the CSV keeps 9 digits
    assert again.replay["open_loop_replay"]["x"]["nrmse_1_30hz"] > 0  # the user's record is still checked


def test_a_model_updated_current_is_read_back_only_by_a_run_that_asks_for_the_update(reference, cache, capfd,
                                                                                      monkeypatch, tmp_path):
    """``oht-twin ilc --model-update`` keeps its current under its own key: a plan with ``model_update`` reads it
    back, a plain plan learns its own; a played current refuses the option."""
    proc = run_cli(capfd, "ilc", "hand_unit_x", "--reference-acc", reference, "--model-update", "--quiet", "--out",
                   tmp_path / "ilc")
    assert proc.returncode == 0, proc.stderr
    monkeypatch.setattr(ld, "run_ilc", _no_ilc)
    assert disturbance.plan_disturbance("hand_unit_x", reference_csv=reference, model_update=True).realize() is not None
    with pytest.raises(AssertionError, match="the ILC ran"):
        disturbance.plan_disturbance("hand_unit_x", reference_csv=reference).realize()
    with pytest.raises(InputError, match="model update does not apply"):
        disturbance.plan_disturbance("hand_unit_x", current_csv=reference, model_update=True)


def test_the_key_changes_with_every_input_the_current_depends_on(reference):
    base = ld.prepare_ilc("hand_unit_x", reference)
    k0 = dc.key(base)
    assert dc.key(ld.prepare_ilc("hand_unit_x", reference)) == k0  # a fresh compile of the same scene
    ref = base.reference.copy()
    ref[100, 0] = np.nextafter(ref[100, 0], np.inf)  # one ulp of one sample
    changed = [ld.ILCSetup(base.scene, base.model, base.axes, base.t, ref, base.method, base.iterations),
               ld.ILCSetup(base.scene, base.model, base.axes, base.t, base.reference, base.method, 5),
               ld.ILCSetup(base.scene, base.model, base.axes, base.t, base.reference, "displacement", 6),
               replace(base, model_update=True),
               replace(base, lead_s=base.lead_s + base.tail_s, tail_s=0.0)]  # the same grid, the record moved
    heavier = ld.prepare_ilc("hand_unit_x", reference)
    heavier.model.body_mass[1] *= 1.0 + 1e-9
    changed.append(heavier)
    keys = [dc.key(s) for s in changed]
    assert k0 not in keys and len(set(keys)) == len(keys)


@pytest.mark.slow
def test_a_corrupt_cache_file_is_learnt_again_and_replaced(reference, cache):
    first = disturbance.plan_disturbance("hand_unit_x", reference_csv=reference).realize().current_a
    (path,) = cache.glob("ilc-*.npz")
    whole = path.read_bytes()
    for broken in (b"not a cache file", whole[:len(whole) // 2]):  # garbage, and a write cut short
        path.write_bytes(broken)
        again = disturbance.plan_disturbance("hand_unit_x", reference_csv=reference).realize().current_a
        assert again.tobytes() == first.tobytes()
        assert dc._read(path, dc.key(ld.prepare_ilc("hand_unit_x", reference)), first.shape) is not None


@pytest.mark.slow
def test_off_disables_the_cache_and_an_unwritable_folder_only_costs_the_ilc(reference, tmp_path, monkeypatch):
    monkeypatch.setenv(dc.ENV, "off")
    assert dc.cache_dir() is None
    off = disturbance.plan_disturbance("hand_unit_x", reference_csv=reference).realize().current_a
    blocker = tmp_path / "a_file"
    blocker.write_text("")
    monkeypatch.setenv(dc.ENV, str(blocker / "cache"))  # a folder inside a file: cannot be made
    on = disturbance.plan_disturbance("hand_unit_x", reference_csv=reference).realize().current_a
    assert on.tobytes() == off.tobytes() and blocker.read_text() == ""
