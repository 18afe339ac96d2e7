"""The synthetic reference kinds: each what its description says, none shaped for a controller."""

import numpy as np
import pytest
from scipy import signal

from conftest import read_result, run_cli
from sysid.plant import InputError
from sysid.reference import HAND_UNIT_PEAK_M, KINDS, oht_reference
from twin import learn_disturbance
from twin.studies import reference_kinds
from twin.studies.reference_kinds import crest

SEEDS = range(10)


@pytest.mark.parametrize("kind", KINDS)
def test_every_kind_is_playable_from_rest_and_scaled(kind):
    """Zero at both ends, no net velocity, the X displacement at the thesis' open-loop scale (800 um)."""
    for seed in (0, 3):
        t, a = oht_reference(seed, kind=kind)
        dt = t[1] - t[0]
        assert np.all(a[[0, -1]] == 0.0)
        assert np.all(np.abs(np.sum(a, axis=0) * dt) < 1e-6 * np.max(np.abs(a), axis=0))
        # its displacement, integrated back with nothing removed (the record is at rest at both ends, so the
        # padded spectrum holds it whole): measured within 0.3 % of 800 um
        pad = 4 * len(a)
        w = 2 * np.pi * np.fft.rfftfreq(pad, dt)
        with np.errstate(divide="ignore", invalid="ignore"):
            gain = np.where(w > 0, -1.0 / w ** 2, 0.0)
        x = np.fft.irfft(np.fft.rfft(a[:, 0], pad) * gain, pad)[:len(a)]
        assert np.max(np.abs(x - x[0])) == pytest.approx(HAND_UNIT_PEAK_M, rel=0.02)


def test_broadband_has_no_dominant_frequency_and_joint_rings_does():
    """Section 4.1: the record "does not exhibit any dominant frequency components and instead spans the entire
    frequency range". Crest (largest 2 Hz band over the median, 1-60 Hz): broadband measured 1.9-4.0 over seeds
    0-9, joint-rings 30-250 (its rings sit at 7-14 Hz by design)."""
    for seed in SEEDS:
        _, bb = oht_reference(seed, kind="broadband")
        _, jr = oht_reference(seed, kind="joint-rings")
        f, p_bb = signal.welch(bb[:, 0], fs=1000.0, nperseg=1000)
        _, p_jr = signal.welch(jr[:, 0], fs=1000.0, nperseg=1000)
        assert crest(f, p_bb) < 8.0 and crest(f, p_jr) > 15.0
        band = (f >= 1.0) & (f <= 60.0)
        assert np.min(p_bb[band]) > 0.05 * np.median(p_bb[band])  # no hole in the band either


def test_broadband_runs_are_distinct():
    """Each run distinct (section 4.1): the X accelerations of different seeds barely correlate (measured
    |r| <= 0.24 for seeds 0-9)."""
    runs = [oht_reference(seed, kind="broadband")[1][:, 0] for seed in SEEDS]
    r = np.corrcoef(runs)
    assert np.max(np.abs(r[np.triu_indices(len(runs), 1)])) < 0.35


def test_an_unknown_kind_is_refused():
    with pytest.raises(InputError, match="joint-rings"):
        oht_reference(0, kind="white")


@pytest.mark.slow
def test_reference_kinds_scenario_writes_the_shares_and_the_figure(tmp_path, capfd):
    proc = run_cli(capfd, "run", "reference_kinds", "--seeds", "0-2", "--out", str(tmp_path))
    assert proc.returncode == 0, proc.stderr
    res = read_result(tmp_path / "results.json")
    for kind in KINDS:
        for row in res["kinds"][kind]["per_seed"].values():
            assert sum(row["x"]["displacement_band_shares"]) == pytest.approx(1.0, abs=1e-9)
    # where the displacement sits: joint-rings at 5-15 Hz, broadband below 3 Hz (measured medians 94 % / 95 %)
    assert res["kinds"]["joint-rings"]["median"]["x"]["displacement_band_shares"][2] > 0.8
    assert res["kinds"]["broadband"]["median"]["x"]["displacement_band_shares"][0] > 0.8
    assert (tmp_path / "reference_kinds.png").stat().st_size > 0


def test_the_kinds_shares_a_foup_scenario_quotes_are_the_studys():
    """The shares below 3 Hz, at 5-15 Hz and above 15 Hz that a FOUP scenario and robustness_families quote beside a user's
    record are the study's medians (X, seeds 0-9, the study's defaults) to half a point."""
    res = reference_kinds.study(list(range(10))).results
    bands = [tuple(b) for b in res["bands_hz"]]
    i, j = bands.index(learn_disturbance.SLOW_BAND_HZ), bands.index(learn_disturbance.AUTHORITY_BAND_HZ)
    above = [k for k, (lo, _) in enumerate(bands) if lo >= learn_disturbance.ABOVE_CUT_FROM_HZ]
    for kind, (slow, authority, high, _) in learn_disturbance.KIND_SHARES.items():
        shares = res["kinds"][kind]["median"]["x"]["displacement_band_shares"]
        assert shares[i] == pytest.approx(slow, abs=0.005) and shares[j] == pytest.approx(authority, abs=0.005)
        # above 15 Hz: the sum of those bands' medians
        assert sum(shares[k] for k in above) == pytest.approx(high, abs=0.005)
