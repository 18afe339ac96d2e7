"""How a peak's change is shown (twin/metrics.py): ``results.json`` keeps ``reduction = 1 - closed / open``, a
reader sees ``-100 reduction`` with its sign."""
import numpy as np
import pytest

from twin.metrics import change_pct, change_text, reduction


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
    # the thesis' own FOUP_XY_RESULTS quote 816.25 -> 506.25 um as -38 %
    assert change_text(reduction(816.25, 506.25)) == "-38 %"
    np.testing.assert_allclose(change_pct(np.array([0.25, -0.6])), [-25.0, 60.0])
    assert isinstance(change_pct(0.25), float)
