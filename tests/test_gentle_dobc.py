"""The gentle DOBC: the twin DOBC at a damped 3 Hz centring and a slower observer, for less harm where the
magnets have no authority (docs/robustness_families.md, "The gentle DOBC")."""

import numpy as np
import pytest

from foreign_references import ring_reference_csv
from twin.closed_loop import run
from twin.design.tuning import GENTLE_TUNING, SHIPPED, twin_dobc, twin_gentle_dobc
from twin.disturbance import plan_disturbance
from twin.loop_response import LoopModel, extremes
from twin.metrics import change_pct, peaks, reductions
from twin.scenes import load_model


@pytest.fixture(scope="module")
def foup_xy():
    model = load_model("foup_xy")
    return model, LoopModel(model, "xy")


def test_the_gentle_dobc_keeps_the_hand_unit_within_1_3x_and_its_hump_below_the_cut_within_1_1x(foup_xy):
    """Each axis driven alone on the linear loop (friction off), 0.5-100 Hz: the gentle DOBC's hand unit at most
    1.29x (measured 1.29x at 33.4 Hz), below its cut at most 1.07x (measured, at 0.7 Hz), its cut 0.25x at 12 Hz
    (measured); the twin DOBC's 1.44x, 1.20x at 3.1 Hz and 0.028x (measured). Stable, the yaw damped more than
    by the twin DOBC (zeta 9.3e-5 against 2.6e-5, measured)."""
    model, lm = foup_xy
    f = np.geomspace(0.5, 100.0, 600)
    gentle, shipped = twin_gentle_dobc(model, "xy"), twin_dobc(model, "xy")
    g = [extremes(f, lm.response(gentle, f).ratio("hand_unit")[:, j]) for j in range(2)]
    s = [extremes(f, lm.response(shipped, f).ratio("hand_unit")[:, j]) for j in range(2)]
    assert max(e["max_ratio"] for e in g) < 1.3 < min(e["max_ratio"] for e in s)
    assert max(e["below_cut_max_ratio"] for e in g) < 1.1
    assert min(e["below_cut_max_ratio"] for e in s) > 1.15
    assert all(0.2 < e["min_ratio"] < 0.3 and 10.0 < e["min_at_hz"] < 14.0 for e in g)
    assert all(e["min_ratio"] < 0.05 for e in s)
    assert np.max(np.abs(lm.closed_loop_poles(gentle))) <= 1.0 + 1e-9
    assert lm.least_damped_mode(gentle)["zeta"] > 2 * lm.least_damped_mode(shipped)["zeta"] > 0
    assert SHIPPED["gentle_dobc"] is twin_gentle_dobc and GENTLE_TUNING.centring_zeta == 1.4


@pytest.mark.slow
def test_on_a_foreign_ring_record_the_gentle_dobc_does_no_harm_where_the_twin_dobc_does(tmp_path):
    """Foreign ring reference 3 on foup_xy, learnt by ILC as `oht-twin ilc` learns it, friction on: the twin DOBC
    makes its worst signal 32 % worse (measured: the hand unit X; its magnet spent on the record's slow motion,
    braked by the stroke governor at the next ring); the gentle DOBC makes no signal worse (measured: worst -1 %).
    Neither hits an end stop. One record, not a generalisation: the page's tables judge nine."""
    dist = plan_disturbance("foup_xy", reference_csv=ring_reference_csv(3, tmp_path / "ring3.csv")).realize()
    model = load_model("foup_xy", friction=True)
    open_peaks = peaks(run(model, dist.current_a, None, axes="xy"))
    worst = {}
    for name, make in (("dobc", twin_dobc), ("gentle_dobc", twin_gentle_dobc)):
        r = run(model, dist.current_a, make(model, "xy"), axes="xy")
        assert r.end_stop_hits == 0, name
        worst[name] = max(change_pct(v) for v in reductions(open_peaks, peaks(r)).values())
    assert worst["dobc"] > 25.0
    assert worst["gentle_dobc"] < 1.0
