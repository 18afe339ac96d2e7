"""Lock-in sweep and TF fit: exact on analytic signals, recover the thesis TFs and the twin's linearization."""
import control
import numpy as np
import pytest

from controllers.thesis_models import THESIS_TFS
from sysid import sweep as sweep_module
from sysid.fit import fit_transfer_function, phase_lag_deg
from sysid.linear_plant import LinearPlant
from sysid.lockin import lockin
from sysid.plant import InputError
from sysid.sweep import check_grid, frequency_grid, sweep
from sysid.validation import peak_lead
from twin.identify import identify, prepare_sweep


def test_lockin_recovers_amplitude_and_phase_over_a_non_integer_window():
    # y = 3 sin(theta + 0.7) + offset; 10.37 periods (not a whole number), 997 samples per period
    theta = 2 * np.pi * np.arange(10340) / 997.0
    y = 3.0 * np.sin(theta + 0.7) + 0.25
    z = lockin(y, theta)
    assert abs(z) == pytest.approx(3.0, rel=1e-12)
    assert np.angle(z) == pytest.approx(0.7, abs=1e-12)


def test_lockin_over_whole_periods_is_eqs_3_3_and_3_4():
    theta = 2 * np.pi * np.arange(10 * 400) / 400.0
    y = 2.0 * np.sin(theta - 1.1)
    z = lockin(y, theta)
    # eq 3.3: (1/10T) int x sin = |x| cos(phi) / 2 ; eq 3.4: (1/10T) int x cos = |x| sin(phi) / 2
    assert np.mean(y * np.sin(theta)) == pytest.approx(z.real / 2, abs=1e-12)
    assert np.mean(y * np.cos(theta)) == pytest.approx(z.imag / 2, abs=1e-12)


@pytest.mark.parametrize("eq,fmax,structure", [("3.8", 25.0, "3.2"), ("3.12", 15.0, "3.11"), ("3.13", 15.0, "3.11")])
@pytest.mark.slow
def test_sweep_and_fit_recover_the_thesis_tf_coefficients_within_1_percent(eq, fmax, structure):
    """The thesis' own TF as the plant (gain in its units): every printed coefficient comes back."""
    tf = THESIS_TFS[eq]
    plant = LinearPlant(tf.tf, 1e-4, ["disturbance_x"], ["hand_unit_pos_x"])
    f = frequency_grid(0.2, fmax, 0.1)
    res = sweep(plant, f, target_amplitude=1.0, pilot_current_a=1.0, settle_tol=1e-3, progress=False)
    # eqs 3.5-3.7: the current adapts so the output stays near the target amplitude; next to a sharp dip
    # (5.7 Hz in eq 3.12, zeta = 0.018) the gain changes a lot in one 0.1 Hz step, as eq 3.7 assumes it won't
    amp = res.output_amplitude
    assert np.mean(np.abs(amp - 1.0) < 0.25) > 0.9 and np.all((amp > 0.4) & (amp < 2.5))
    fit = fit_transfer_function(f, res.response, structure)
    num = np.roots(tf.num)
    den = np.roots(tf.den)

    def factors(roots):
        pairs = sorted([r for r in roots if r.imag > 0], key=lambda r: abs(r))
        return [np.array([1.0, -2 * r.real, abs(r) ** 2]) for r in pairs]

    want = sorted(factors(num), key=lambda q: q[2]) + sorted(factors(den), key=lambda q: q[2])
    got = sorted(fit.zero_factors, key=lambda q: q[2]) + sorted(fit.pole_factors, key=lambda q: q[2])
    for q_got, q_want in zip(got, want):
        np.testing.assert_allclose(q_got, q_want, rtol=0.01)
    assert fit.gain == pytest.approx(tf.num[0], rel=0.01)


# every 0.2 Hz: on hand_unit_x the features are as close as on the thesis' 0.1 Hz grid (worst 0.31 % against
# 0.29 %, measured) for half the simulated time. From 1 Hz, not the thesis' 0.2 Hz: no scene's linearization has
# a feature below 3 Hz on these axes, and the same features came back from either start (errors within 1e-4 of
# each other, measured) while 0.2-1 Hz took about 30 % of the sweep's time
@pytest.mark.parametrize("scene,axis,df", [("hand_unit_x", "x", 0.2), ("foup_x", "x", 0.2), ("foup_xy", "y", 0.2)])
@pytest.mark.slow
def test_sweep_on_the_twin_recovers_its_linearization_features_within_2_percent(scene, axis, df):
    """Friction off, 200 um: resonances and anti-resonances of the fit vs the twin's mjd_transitionFD.

    Run at a 2e-4 s physics step to keep the suite short; the linearization is taken at the same step.
    """
    setup = prepare_sweep(scene, axis=axis, timestep=2e-4,
                          grid=(1.0, 25.0 if scene == "hand_unit_x" else 15.0, df))
    ident = identify(setup, progress=False)
    feats = ident["features"]
    assert len(feats["linearization"]["resonances_hz"]) >= 2
    for err in feats["resonance_rel_error"] + feats["antiresonance_rel_error"]:
        assert err < 0.02
    assert abs(ident["phase"]["phase_lag_deg"]) < 1.5  # no friction: no extra lag
    val = ident["validation"]
    assert val.nrmse < 0.1 and abs(val.lead["lead_deg"]) < 3.0


@pytest.mark.slow
def test_friction_on_shows_as_a_phase_lag_against_the_fit():
    setup = prepare_sweep("hand_unit_x", grid=(1.0, 12.0, 0.5), friction=True)
    ident = identify(setup, progress=False)
    # measured on this grid: 6.8 deg of Bode lag, an 11.1 deg lead in time (the thesis: 15 / 16.98 deg)
    assert 5.0 < ident["phase"]["phase_lag_deg"] < 8.6
    # and the fitted model leads the frictional twin in time (eqs 3.9-3.10)
    assert 8.0 < ident["validation"].lead["lead_deg"] < 14.0


def test_peak_lead_of_a_shifted_sine_is_its_phase_shift():
    dt = 1e-4
    t = np.arange(0, 1.0, dt)
    w = 2 * np.pi * 9.0
    window = np.exp(-((t - 0.5) / 0.4) ** 2)  # slow envelope: extrema sit half a period apart
    model = window * np.sin(w * t)
    measured = window * np.sin(w * t - np.radians(15.0))
    lead = peak_lead(t, model, measured)
    assert lead["omega_rad_s"] == pytest.approx(w, rel=0.02)
    assert lead["lead_deg"] == pytest.approx(15.0, abs=1.0)


def test_phase_lag_of_a_delayed_measurement():
    f = np.linspace(1, 20, 50)
    tf = THESIS_TFS["3.8"]
    fit = fit_transfer_function(f, tf.response(f), "3.2")
    lag = phase_lag_deg(f, tf.response(f) * np.exp(-1j * np.radians(8.0)), fit)
    assert lag["phase_lag_deg"] == pytest.approx(8.0, abs=0.05)


@pytest.mark.parametrize("grid,msg", [((0.2, 6000.0, 1.0), "Nyquist"), ((0.2, 0.1, 0.1), "empty"),
                                      ((0.0, 5.0, 0.1), "positive"), ((0.2, 5.0, -0.1), "positive"),
                                      ((0.2, 25.0, 1e-9), "more than 10000")])
def test_bad_grids_are_refused_before_any_simulation(grid, msg):
    with pytest.raises(InputError, match=msg):
        check_grid(frequency_grid(*grid), 1e-4)


def test_bad_amplitude_and_unsorted_grid_are_refused():
    plant = LinearPlant(THESIS_TFS["3.8"].tf, 1e-4, ["disturbance_x"], ["hand_unit_pos_x"])
    with pytest.raises(InputError, match="amplitude"):
        sweep(plant, [1.0, 2.0], target_amplitude=0.0, progress=False)
    with pytest.raises(InputError, match="increasing"):
        sweep(plant, [2.0, 1.0], progress=False)
    with pytest.raises(InputError, match="amplitude"):
        prepare_sweep("hand_unit_x", target_amplitude_m=-1e-6)
    with pytest.raises(InputError, match="friction"):
        prepare_sweep("hand_unit_x", friction=True, timestep=2e-4)


def test_a_grid_split_across_copies_measures_what_one_copy_measures():
    """Copies that finish early take over part of another block: the FRF does not depend on the split.

    Eq 3.12 (a sharp 5.7 Hz dip) sampled at 1 kHz, on 0.5-15 Hz: two and three copies measure what one does
    within 1.4e-3 (measured 7.0e-4 / 6.6e-4, inside the 3e-3 settle rule), and all three within 1.2 % of the
    sampled plant's response (measured 1.127 % for each: the lock-in next to the dip, not the split); every
    copy's current keeps the output near the target.
    """
    tf = THESIS_TFS["3.12"]
    dt = 1e-3
    f = frequency_grid(0.5, 15.0, 0.25)
    exact = control.sample_system(tf.tf, dt, "zoh")(np.exp(2j * np.pi * f * dt))
    runs = {}
    for par in (1, 2, 3):
        plant = LinearPlant(tf.tf, dt, ["disturbance_x"], ["hand_unit_pos_x"])
        runs[par] = sweep(plant, f, target_amplitude=1.0, pilot_current_a=1.0, parallel=par, progress=False)
    assert runs[1].meta["blocks_taken_over"] == 0
    for par in (2, 3):
        r = runs[par]
        assert r.meta["blocks"] == par and r.meta["blocks_taken_over"] >= 1
        assert np.max(np.abs(r.response / runs[1].response - 1)) < 1.4e-3
        # one copy's own range (measured 0.26-1.96 next to the dip): a taken-over pilot does not skew it
        assert np.all((r.output_amplitude > 0.25) & (r.output_amplitude < 2.0))
    for r in runs.values():
        assert np.max(np.abs(r.response / exact - 1)) < 0.012


def test_a_pilot_on_the_frictional_twin_sets_the_current_for_the_target_amplitude():
    """A block's first frequency is set from a 0.1 A pilot, where the bearing's Coulomb friction holds the gain
    down; once settled, the current is set again from the settled gain. On ``hand_unit_x`` with friction, 18.9 Hz
    swept from rest measures what the sweep arriving from 18.5 Hz measures there.

    Measured: output 0.95 of the 200 um target and the gain 0.36 % off the arriving sweep's (with the pilot's
    current kept: 1.84x the target and 4.9 % off, the glitch a split sweep showed at its seams).
    """
    setup = prepare_sweep("hand_unit_x", friction=True)
    kw = dict(input=setup.actuator, output=setup.sensor, target_amplitude=setup.target_amplitude_m,
              progress=False, parallel=1)
    from_rest = sweep(setup.plant, [18.9, 19.0], **kw)
    arriving = sweep(setup.plant, [18.5, 18.6, 18.7, 18.8, 18.9], **kw)
    assert from_rest.meta["current_reset_hz"] == [18.9] and arriving.meta["current_reset_hz"] == [18.5]
    assert 0.9 < from_rest.output_amplitude[0] / setup.target_amplitude_m < 1.1
    assert abs(from_rest.response[0] / arriving.response[-1] - 1) < 0.01


def test_a_settled_period_opens_the_window_and_the_next_confirms_it_from_inside():
    """A plant that settles within a period: each frequency costs its 10-period window and nothing more (the
    first period after the step, confirmed by the second, is the window's first), plus one pilot."""
    dt = 1e-4
    plant = LinearPlant(control.tf([1.0], [1 / (2 * np.pi * 1000.0), 1.0]), dt, ["disturbance_x"],
                        ["hand_unit_pos_x"])
    f = frequency_grid(1.0, 20.0, 1.0)
    res = sweep(plant, f, target_amplitude=1.0, pilot_current_a=1.0, parallel=1, progress=False)
    n_window, n_pilot = np.round(10 / (f * dt)), np.round(2 / (f * dt))
    assert res.simulated_s == pytest.approx((n_pilot[0] + np.sum(n_window)) * dt, rel=1e-12)
    assert res.meta["current_reset_hz"] == []  # a linear plant: the pilot's gain is the target's
    # the window kept the settled period's samples with their phase: the sampled plant's response to what the
    # frequency step leaves in the first period (measured 1.15e-6; a window one sample off in phase would be
    # 2 pi f dt = 6e-4 off at 1 Hz)
    exact = control.sample_system(control.tf([1.0], [1 / (2 * np.pi * 1000.0), 1.0]), dt, "zoh")
    np.testing.assert_allclose(res.response, exact(np.exp(2j * np.pi * f * dt)), rtol=2.5e-6)


@pytest.mark.parametrize("periods", [1, 10])
def test_a_settling_blocks_work_left_counts_the_window_still_to_come(periods):
    """The estimate a take-over splits on: a block in its second settle period has that period left and then
    the rest of its window. With a longer window the first period opens it and the second is in it (``periods -
    2`` more); a one-period window ends with the second period (none more)."""
    n_period = 100
    rule = sweep_module._SettleRule(n_window=np.array([periods * n_period]), n_period=np.array([n_period]),
                                    min_periods=2, max_samples=10_000, tol=1e-3)
    b = sweep_module._Block(freqs=np.array([0]), phase="settle", left=n_period, settled=n_period)
    window_left = (periods - 2) * n_period if periods > 1 else 0
    assert sweep_module._left_in(b, np.zeros(1), rule) == n_period + window_left


def test_the_progress_total_ends_at_the_simulated_time(monkeypatch):
    """The bar's total (the schedule plus what adaptive settling, fresh windows and taken-over pilots add as
    they happen) ends where the simulation does, whatever the settle options."""
    totals = []

    class Bar:
        def __init__(self, total):
            self.total, self.n = total, 0.0

        def update(self, d):
            self.n += d

        def close(self):
            totals.append((self.total, self.n))

    monkeypatch.setattr(sweep_module, "_progress", lambda total, dt, enabled, desc: Bar(round(total * dt, 3)))
    tf = THESIS_TFS["3.8"]
    for kw in ({}, {"periods": 1}, {"max_settle_s": 0.0}, {"max_settle_s": 0.5}, {"min_settle_periods": 3}):
        plant = LinearPlant(tf.tf, 1e-3, ["disturbance_x"], ["hand_unit_pos_x"])
        res = sweep(plant, frequency_grid(0.5, 20.0, 0.5), target_amplitude=1.0, pilot_current_a=1.0, parallel=2,
                    **kw)
        total, done = totals[-1]
        assert total == pytest.approx(res.simulated_s, abs=1e-6) and done == pytest.approx(total, abs=1e-6), kw
