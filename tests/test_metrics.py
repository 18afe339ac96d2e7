"""How a peak's change is shown (twin/metrics.py): ``results.json`` keeps ``reduction = 1 - closed / open``, a
reader sees ``-100 reduction`` with its sign."""
import numpy as np
import pytest

from twin.closed_loop import Run
from twin.metrics import change_pct, change_text, clamp_text, foup_clamp, reduction


@pytest.mark.parametrize("red, digits, text", [
    (0.25, 0, "-25 %"),  # a quarter smaller
    (-0.6, 0, "+60 %"),  # 60 % larger
    (0.0, 0, "0 %"),  # neither: no sign
    (0.004, 0, "0 %"),  # rounds to zero: no "-0 %"
    (-0.004, 1, "+0.4 %"),
    (0.5531, 1, "-55.3 %"),
    (-2.04, 0, "+204 %"),
    (1.0, 0, "-100 %"),
    (None, 0, "n/a"),
    (float("nan"), 1, "n/a"),
    (np.float64(0.38), 0, "-38 %"),
])
def test_change_text_signs_a_reduction_as_the_change_a_reader_sees(red, digits, text):
    assert change_text(red, digits) == text


def test_change_is_closed_over_open_minus_one():
    open_peak, closed_peak = 622.0, 464.0
    assert change_pct(reduction(open_peak, closed_peak)) == pytest.approx(100 * (closed_peak / open_peak - 1))
    assert change_text(reduction(open_peak, closed_peak)) == "-25 %"
    # the thesis quotes Figure 4-12's 816.25 -> 506.25 um as -38 % (section 4.3.2)
    assert change_text(reduction(816.25, 506.25)) == "-38 %"
    np.testing.assert_allclose(change_pct(np.array([0.25, -0.6])), [-25.0, 60.0])
    assert isinstance(change_pct(0.25), float)


def _clamped_run(travel_over_gap, gap_m=700e-6):
    travel = np.asarray(travel_over_gap, float)[:, None] * gap_m
    n = len(travel)
    z = np.zeros((n, 1))
    return Run(np.arange(n) * 1e-4, z, z, z, z, z, 0, 0.0, "x", {}, travel, np.array([gap_m]))


def test_clamp_impacts_count_every_entry_onto_either_end_and_the_summary_names_them():
    """An impact is an entry into |travel| >= gap (a bounce off the end and back onto it is another): here one at
    the start, two on the + end, one on the - end."""
    run = _clamped_run([1.0, 0.5, 1.1, 1.2, 0.9, 1.05, 0.2, -1.3, -0.99])
    assert run.clamp_impacts == 4
    calm = _clamped_run([0.0, 0.3, -0.6, 0.99])
    assert calm.clamp_impacts == 0
    assert Run(calm.t, *[np.zeros((4, 1))] * 5, 0, 0.0, "x").clamp_impacts == 0  # no clamp
    clamp = foup_clamp({"open_loop": run, "dobc": calm})
    assert clamp == {"gap_m": {"x": 700e-6}, "travel_peak_m": {"open_loop": {"x": pytest.approx(910e-6)},
                                                                "dobc": {"x": pytest.approx(693e-6)}},
                     "impacts": {"open_loop": 4, "dobc": 0}}
    assert clamp_text(clamp, {"open_loop": "open loop", "dobc": "DOBC"}) == \
        "FOUP clamp travel (gap 700 um): open loop 910 um, 4 impacts; DOBC 693 um, 0 impacts"
    assert foup_clamp({"open_loop": Run(calm.t, *[np.zeros((4, 1))] * 5, 0, 0.0, "x")}) == {}
    # a slide without ends: travel, but nothing to hit
    unlimited = Run(calm.t[:3], *[np.zeros((3, 1))] * 5, 0, 0.0, "x", {}, np.array([[0.0], [2e-3], [3e-3]]),
                    np.array([np.inf]))
    assert unlimited.clamp_impacts == 0 and foup_clamp({"open_loop": unlimited}) == {}
