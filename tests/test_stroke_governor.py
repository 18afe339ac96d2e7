"""The stroke governor: the braking curve's algebra, a magnet pushed outward by everything stopping in time, the
housing reader, and every shipped controller kept off its end stops by slow forcing at full actuation current
and by a reference written elsewhere."""
import numpy as np
import pytest

from controllers.constants import CONTROL_FORCE_CONSTANT_N_PER_A, CONTROL_PEAK_FORCE_N, CONTROL_STROKE_M
from controllers.stroke import MOST_OF_THE_COIL, GovernorSettings, StrokeGovernor, housing_sos
from foreign_references import ring_reference_csv
from twin.closed_loop import run
from twin.design.tuning import SHIPPED
from twin.disturbance import plan_disturbance
from twin.scenes import load_model
from twin.studies.robustness_families import slow_forcing

DT = 1e-4
LIMIT_A = CONTROL_PEAK_FORCE_N / CONTROL_FORCE_CONSTANT_N_PER_A
COIL_MPS2 = CONTROL_PEAK_FORCE_N / 1.0  # 33 N on the 1 kg magnet


def _governor(**settings) -> StrokeGovernor:
    return StrokeGovernor(DT, stroke_m=CONTROL_STROKE_M, moving_mass_kg=1.0,
                          force_per_amp=CONTROL_FORCE_CONSTANT_N_PER_A, limit_a=LIMIT_A,
                          settings=GovernorSettings(**settings))


@pytest.mark.parametrize("brake_share", [1.0, GovernorSettings().brake_share])
@pytest.mark.parametrize("housing_mps2", [0.0, 10.0, 30.0])
def test_on_the_braking_curve_the_band_is_the_curves_brake_and_at_rest_the_full_current(housing_mps2, brake_share):
    """w = sqrt(2 a_b r) with a_b = beta (33 - A): towards the stop the band's edge is exactly the current that
    decelerates the magnet at a_b against the housing's A, -m (a_b + A) / gear (-limit at beta = 1; derivation
    in controllers.stroke), and beyond the curve the full current. A magnet at rest in the centre may use the
    whole current either way while the housing leaves the coil room (A <= 10 m/s^2: the band's edge is
    m (lam sqrt(2 a_b S_g) - A) / gear >= 14 A)."""
    gov = _governor(brake_share=brake_share)
    a_b = brake_share * (COIL_MPS2 - housing_mps2)
    brake = -(a_b + housing_mps2) / CONTROL_FORCE_CONSTANT_N_PER_A  # the 1 kg magnet
    for room in (1e-3, 4e-3, 9e-3):
        x = gov.governed_stroke_m - room
        w = np.sqrt(2 * a_b * room) * (1 - 1e-12)  # on the curve, from below
        low, high = gov.band(np.array([x, -x]), np.array([w, -w]), np.full(2, housing_mps2))
        assert high[0] == pytest.approx(brake, rel=1e-6)  # towards +S: brake
        assert low[1] == pytest.approx(-brake, rel=1e-6)  # the mirror image towards -S
        low, high = gov.band(np.array([x]), np.array([1.01 * w]), np.full(1, housing_mps2))
        assert high[0] == -LIMIT_A  # beyond the curve: all there is
    assert brake_share < 1 or brake == pytest.approx(-LIMIT_A, rel=1e-9)
    if housing_mps2 <= 10.0:
        low, high = gov.band(np.zeros(1), np.zeros(1), np.full(1, housing_mps2))
        assert low[0] == -LIMIT_A and high[0] == LIMIT_A


@pytest.mark.parametrize("side", [1.0, -1.0], ids=["towards +S", "towards -S"])
@pytest.mark.parametrize("brake_share", [1.0, GovernorSettings().brake_share])
def test_a_magnet_pushed_outward_by_command_and_housing_stops_before_the_governed_stroke(brake_share, side):
    """The worst case the curve is built for: from the centre at rest or at 95 % of the full coil's braking
    speed there (sqrt(2 (33 - A) S_g): beyond the curve when beta < 1), with housing bounds of 0, 10, 30 and
    31.35 m/s^2 (the cap), the controller asks for the full current outward every sample and the housing
    accelerates at its bound the same way, towards either stop. The magnet (exact state, 10 kHz, all eight cases
    as one batch) never passes S_g by more than 1 um, and the governor still lets it use the stroke (it comes
    within 0.2 mm). At beta 0.25 the band is empty near the stop at 30 m/s^2 and from the centre out at the cap
    (no single current meets both sides' worst cases); when the upper bound won there, the magnet driven towards
    -S passed its stop in all four of those cases (13.6 mm at 30 m/s^2, 37 mm at the cap, in this simulation
    without a stop; towards +S it held), so the stop the magnet would reach first wins."""
    gov = _governor(brake_share=brake_share)
    a, share = np.meshgrid([0.0, 10.0, 30.0, gov.housing_cap_mps2], [0.0, 0.95])
    a, share = a.ravel(), share.ravel()
    x, v = np.zeros_like(a), side * share * np.sqrt(2 * (COIL_MPS2 - a) * gov.governed_stroke_m)
    x_max = np.zeros_like(a)
    for _ in range(20000):
        i = gov.clip(np.full_like(a, side * LIMIT_A), x, v, a)
        v = v + (CONTROL_FORCE_CONSTANT_N_PER_A * i + side * a) * DT  # relative: coil force plus the housing
        x = x + v * DT
        np.maximum(x_max, side * x, out=x_max)
    assert np.all(x_max <= gov.governed_stroke_m + 1e-6), x_max
    assert np.all(x_max >= gov.governed_stroke_m - 0.2e-3), x_max


def test_the_housing_reader_reads_a_sines_acceleration_and_holds_its_peak():
    """s^2 w^2 / (s + w)^2 at 5 Hz with a 100 Hz corner: |H| = w^2 / (1 + (f / fc)^2) -> 0.9975 of X w^2; the
    bound counted on is floor + gain * that peak."""
    gov = _governor()
    gov.reset(1, 1)
    f, amp = 5.0, 1e-3
    t = np.arange(int(1.0 / DT)) * DT
    for x in amp * np.sin(2 * np.pi * f * t):
        bound = gov.read_housing(np.full((1, 1), x))
    peak = amp * (2 * np.pi * f) ** 2 / (1 + (f / 100.0) ** 2)
    s = gov.settings
    assert float(bound[0, 0]) == pytest.approx(s.housing_floor_mps2 + s.housing_gain * peak, rel=0.01)
    assert housing_sos(DT, 100.0).shape == (1, 6)


def test_the_housing_bound_never_takes_more_than_most_of_the_coil():
    gov = _governor()
    gov.reset(1, 1)
    for x in (0.0, 1e-3, -1e-3, 0.0):  # a violent shake
        bound = gov.read_housing(np.full((1, 1), x))
    assert float(bound[0, 0]) == pytest.approx(MOST_OF_THE_COIL * COIL_MPS2)


def test_bad_settings_are_refused():
    for kw, needle in (({"margin_m": -1.0}, "margin_m"), ({"rate_hz": 0.0}, "rate_hz"),
                       ({"sense_hz": 6000.0}, "sense_hz"), ({"housing_gain": np.nan}, "housing_gain")):
        with pytest.raises(ValueError, match=needle):
            _governor(**kw)
    with pytest.raises(ValueError, match="margin_m"):
        _governor(margin_m=CONTROL_STROKE_M)
    for share in (0.0, 1.5, float("nan")):
        with pytest.raises(ValueError, match="brake_share"):
            _governor(brake_share=share)


#: every shipped controller, as the scenarios build it
@pytest.fixture(scope="module")
def hard_inputs(tmp_path_factory):
    """foup_xy's slow forcing at the actuation VCAs' full 10 A (a step, 0.5-3 Hz sines, a 0.5-50 Hz chirp), and a
    ring reference written apart from the project (tests/foreign_references.py), learnt by the ILC."""
    model = load_model("foup_xy")
    inputs = slow_forcing(model, "xy", 3.0)
    # smaller pushes than the full current's: a 3 A step, and 6 A reached in a 50 ms ramp (Y opposite, 0.3 s later)
    t = np.arange(len(inputs["step"])) * DT
    inputs["step_3a"] = np.column_stack([np.where(t >= 0.2, 3.0, 0.0), np.where(t >= 0.5, -3.0, 0.0)])
    inputs["ramp_6a"] = np.column_stack([6.0 * np.clip((t - 0.2) / 0.05, 0, 1), -6.0 * np.clip((t - 0.5) / 0.05, 0, 1)])
    ref = ring_reference_csv(1, tmp_path_factory.mktemp("foreign") / "ref.csv")
    inputs["foreign ring 1"] = plan_disturbance("foup_xy", reference_csv=ref).realize(progress=False).current_a
    return model, inputs


def _hits(r) -> list[tuple[int, int]]:
    """(sample, axis) of each arrival at an end stop (as twin.closed_loop counts them)."""
    at = np.abs(r.moving_mass) >= CONTROL_STROKE_M - 1e-5
    k, a = np.nonzero(at[1:] & ~at[:-1])
    return list(zip(k + 1, a))


#: hits measured where the housing outran the coil's authority (FOUP impacts on the clamp ends); none elsewhere.
#: The LQG's count moves with rounding (its law's unstable pair grows what the encoder's counts do not show,
#: tests/test_lqg.py) and with which side of an empty band the governor keeps: compiled, 1 (X at 2.051 s, after
#: the housing shook at 345 m/s^2; 2 while the upper bound won). The compiled law sums in order, so its count
#: does not depend on the BLAS
MEASURED_HITS = {("lqg", "chirp"): 1}
#: the inputs of :func:`hard_inputs`, by name
HARD = ("step", "step_3a", "ramp_6a", "sine_0.5hz", "sine_1hz", "sine_2hz", "sine_3hz", "chirp", "foreign ring 1")


@pytest.mark.parametrize("label", HARD)
@pytest.mark.parametrize("name", list(SHIPPED))
@pytest.mark.slow
def test_no_shipped_controller_strikes_an_end_stop_while_the_housing_stays_within_the_coils_authority(
        name, label, hard_inputs):
    """Before the governor these inputs made 91-1566 hits per controller (slow forcing, foup_xy, measured) and
    the twin DOBC 9-15 per foreign reference. Now a hit can only come where the hand unit, in the 50 ms before
    it, accelerated harder than the coil can push its magnet (33 m/s^2): the chirp shakes it at up to 51 m/s^2
    near 10 Hz, where no coil force keeps a magnet with the housing. Measured with the shipped brake share
    (0.25): none for any controller on any of these inputs but the LQG on the chirp (1) (friction off, as here);
    and none with friction on for steps and 50 ms ramps of 1, 2, 3, 4, 6, 8, -5 and -10 A, though every magnet
    reaches 10.2-10.7 mm;
    with the full-coil curve (1.0) 3 for the shaped DOBC and 4 for the LQG on the chirp. The chirp at 10 A swings
    the hand unit 13 mm and throws the FOUP onto its clamp ends (open-loop FOUP peaks 85-113 m/s^2): the LQG's
    hit comes after the housing was knocked at 345 m/s^2, ten times what any coil force can follow."""
    model, inputs = hard_inputs
    assert set(inputs) == set(HARD)
    r = run(model, inputs[label], SHIPPED[name](model, "xy"), axes="xy")
    housing = np.abs(np.gradient(np.gradient(r.hand_unit, DT, axis=0), DT, axis=0))
    for k, a in _hits(r):
        shake = housing[max(k - 500, 0):k, a].max()
        assert shake > COIL_MPS2, f"{name} on {label}: hit at {k * DT:.4f} s with the hand unit at {shake:.1f} m/s^2"
    assert r.end_stop_hits <= MEASURED_HITS.get((name, label), 0), f"{name} on {label}: {r.end_stop_hits} hits"


@pytest.mark.parametrize("name", ["pid", "dobc"])
def test_the_compiled_governor_picks_the_same_side_of_an_empty_band_as_numpy(name):
    """The 10 A step shakes the housing so that the band is empty around the centre for ~1950 of 15000 samples
    (measured, foup_xy, friction off; the DOBC keeps the lower bound in 563 of them, the upper in 1416): the
    compiled loop gives the numpy loop's currents bit for bit there too, so it picks the same side."""
    model = load_model("foup_xy")
    cur = slow_forcing(model, "xy", 1.5)["step"]
    empty, kept_low = [], []
    ctl = SHIPPED[name](model, "xy")
    clip = ctl.governor.clip

    def counting(c, x, v, a):
        low, high = ctl.governor.band(x, v, a)
        out = clip(c, x, v, a)
        empty.append(bool(np.any(low > high)))
        kept_low.append(bool(np.any((low > high) & (out == low))))
        return out

    ctl.governor.clip = counting
    python = run(model, cur, ctl, axes="xy", compiled=False)
    compiled = run(model, cur, SHIPPED[name](model, "xy"), axes="xy")
    assert sum(empty) > 1000 and 100 < sum(kept_low) < sum(empty)  # both sides win somewhere
    np.testing.assert_array_equal(compiled.control_current, python.control_current)
