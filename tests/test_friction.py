"""Bearing friction laws (twin/friction.py): physical truths of each law, and the twin's lag measurement."""
import importlib.util
import math

import numpy as np
import pytest

from conftest import ROOT
from sysid.plant import InputError
from twin import friction as F
from twin.calibrate import bearing_friction_n
from twin.cli import guarded
from twin.studies import friction_models as FM

LUGRE = F.CANUDAS_LUGRE  # sigma0 1e5 N/m, sigma1 316 N s/m, sigma2 0.4 N s/m, Fc 1 N, Fs 1.5 N, vs 1 mm/s
DT = 1e-4


def _hold_velocity(law, v, steps, z=0.0):
    for _ in range(steps):
        z_next = law.update(z, v, DT)
        force = law.force(z, z_next, v, DT)
        z = z_next
    return z, force


@pytest.mark.parametrize("v", [-0.02, -1e-3, -2e-4, 3e-4, 1e-3, 5e-3, 0.05])
def test_lugre_steady_state_is_its_stribeck_curve(v):
    z, force = _hold_velocity(LUGRE, v, 20000)
    assert z == pytest.approx(math.copysign(float(LUGRE.curve(v)), v) / LUGRE.sigma0_npm, rel=1e-9)
    assert force == pytest.approx(float(LUGRE.steady_force(v)), rel=1e-9)
    assert force == pytest.approx(float(F.Stribeck(1.0, 1.5, 1e-3, 0.4).force(v)), rel=1e-9)


def test_lugre_update_is_the_exact_ode_solution_even_for_stiff_bristles():
    v = 2e-3
    z_fine = 0.0
    n = 10000
    law = F.LuGre(1e5, 0.0, 0.0, 1.0, 1.5, 1e-3)
    for _ in range(n):  # RK4 at dt/n on dz/dt = v - sigma0 |v| z / g(v)
        a = law.sigma0_npm * abs(v) / float(law.curve(v))
        h = DT * 50 / n

        def rhs(z):
            return v - a * z

        k1 = rhs(z_fine); k2 = rhs(z_fine + h * k1 / 2); k3 = rhs(z_fine + h * k2 / 2); k4 = rhs(z_fine + h * k3)
        z_fine += h * (k1 + 2 * k2 + 2 * k3 + k4) / 6
    assert law.update(0.0, v, 50 * DT) == pytest.approx(z_fine, rel=1e-9)
    stiff = F.LuGre(1e12, 0.0, 0.0, 1.0, 1.5, 1e-3)  # h = sigma0 |v| dt / g = 1.3e5: no step limit
    assert stiff.update(0.0, v, DT) == pytest.approx(float(stiff.curve(v)) / 1e12, rel=1e-12)


def test_lugre_presliding_is_a_spring_of_stiffness_sigma0():
    """A displacement far below Fs / sigma0 (15 um here) deflects the bristles, no sliding: F = sigma0 x."""
    x = 0.01 * LUGRE.fs_n / LUGRE.sigma0_npm  # 0.15 um
    steps = 1000
    z, _ = _hold_velocity(LUGRE, x / (steps * DT), steps)
    _, force = _hold_velocity(LUGRE, 0.0, 10, z)  # at rest: the bristle force alone
    assert force / x == pytest.approx(LUGRE.sigma0_npm, rel=0.01)
    back, _ = _hold_velocity(LUGRE, -x / (steps * DT), steps, z)
    assert abs(back) < 0.01 * x  # elastic: it comes back to zero


@pytest.mark.parametrize("law", [F.coulomb(1.2), F.Stribeck(1.0, 1.5, 1e-3, 0.4), LUGRE, F.LuGre(2e6, 2e3, 0, 2, 3, 1e-2)])
def test_friction_dissipates_over_a_cycle(law):
    for f_hz in (0.5, 5.0, 20.0):
        _, v, force = F.force_trace(law, 200e-6, f_hz)
        if isinstance(law, F.Stribeck):
            assert np.all(force * v >= 0)  # a static map dissipates at every instant
        work_per_cycle = np.mean(force * v) / f_hz  # [J] taken from the bearing's motion
        assert work_per_cycle > 0


def test_coulomb_describing_function_is_textbook():
    """N = j 4 Fc / (pi X) whatever the frequency; a viscous term adds j sigma2 w."""
    x = 200e-6
    n = F.describing_function(F.coulomb(1.5), x, [0.5, 3.0, 12.0])
    np.testing.assert_allclose(n, 1j * 4 * 1.5 / (np.pi * x), rtol=1e-5)
    n2 = F.describing_function(F.Stribeck(1.5, 1.5, 1.0, 30.0), x, [3.0])
    assert n2[0] == pytest.approx(1j * (4 * 1.5 / (np.pi * x) + 30.0 * 2 * np.pi * 3.0), rel=1e-5)


def test_calibrated_coulomb_on_a_static_compliance_is_the_describing_function_formula():
    """On a flat compliance H the median lag is atan(4 Fc H / (pi X)): twin.calibrate.bearing_friction_n."""
    h = 4e-5  # m/N
    lin = FM.Linear("flat", np.full(5, h + 0j), 22.0, np.geomspace(0.5, 5, 5))
    assert FM.df_level(F.coulomb(1.0), lin, 15.0) == pytest.approx(bearing_friction_n(h, 15.0), rel=1e-3)


def test_passive_friction_at_the_drive_point_leads_above_the_last_resonance():
    """Above the last resonance H is mass-like (negative real): 1 + N H with Im N > 0 has a negative angle."""
    n = F.describing_function(LUGRE, 200e-6, [30.0])
    assert F.df_lag_deg(n, np.array([-3e-5 + 0j]))[0] < 0
    assert F.df_lag_deg(n, np.array([3e-5 + 0j]))[0] > 0


@pytest.mark.parametrize("make, match", [
    (lambda: F.Stribeck(-1.0, 1.0), "fc_n = -1.0 must be >= 0"),
    (lambda: F.Stribeck(1.0, 0.5), "breakaway fs_n = 0.5 N must be >= Coulomb"),
    (lambda: F.Stribeck(1.0, 1.5, vs_mps=0.0), "vs_mps = 0.0 must be > 0"),
    (lambda: F.LuGre(-1e5, 300, 0.4, 1, 1.5, 1e-3), "sigma0_npm = -100000.0 must be > 0"),
    (lambda: F.LuGre(1e5, -1, 0.4, 1, 1.5, 1e-3), "sigma1_nspm = -1 must be >= 0"),
    (lambda: F.LuGre(1e5, 300, float("nan"), 1, 1.5, 1e-3), "sigma2_nspm = nan"),
    (lambda: F.FrictionLoss(-0.5), "frictionloss fc_n = -0.5"),
    (lambda: F.FrictionLoss(1.0, impedance=1.0), "impedance = 1.0 must be in"),
    (lambda: F.BearingPlant("hand_unit_x", law="stribeck"), "must be None, FrictionLoss"),
    (lambda: FM.band("hand_unit_x", points=1), "points = 1 must be >= 2"),
])
def test_bad_parameters_are_refused(make, match):
    with pytest.raises(InputError, match=match):
        make()


# --- the twin: short sweeps on hand_unit_x (each point ~1-2 s) ---

@pytest.fixture(scope="module")
def lin():
    return FM.linear_model("hand_unit_x", np.array([2.0, 6.0]))


def test_no_friction_no_lag_against_the_linear_model(lin):
    r = FM.measure_lag("hand_unit_x", None, lin.f_hz, lin=lin, periods=3)
    assert np.max(np.abs(r["lag_deg"])) < 0.1, r
    np.testing.assert_allclose(r["output_amplitude_m"], 200e-6, rtol=0.05)
    lin6 = FM.Linear(lin.scene, lin.h_m_per_n[1:], lin.gear_n_per_a, lin.f_hz[1:])
    zero = FM.measure_lag("hand_unit_x", F.coulomb(0.0), lin6.f_hz, lin=lin6, periods=3)  # the per-step path
    assert abs(zero["lag_deg"][0] - r["lag_deg"][1]) < 1e-6


def test_coulomb_through_the_damper_path_matches_a_hard_mujoco_frictionloss(lin):
    """The same 1.52 N Coulomb law two ways: per-step implicit damper vs MuJoCo's frictionloss constraint made
    hard (solimp d = 0.9999). MuJoCo's default soft constraint (d = 0.9) lags far less at low frequency: it is
    a damper below a few mm/s."""
    f = lin.f_hz[:1]
    lin1 = FM.Linear(lin.scene, lin.h_m_per_n[:1], lin.gear_n_per_a, f)
    applied = FM.measure_lag("hand_unit_x", F.coulomb(1.52413), f, lin=lin1, periods=3)["lag_deg"][0]
    hard = FM.measure_lag("hand_unit_x", F.FrictionLoss(1.52413, impedance=0.9999), f, lin=lin1, periods=3)["lag_deg"][0]
    soft = FM.measure_lag("hand_unit_x", F.FrictionLoss(1.52413), f, lin=lin1, periods=3)["lag_deg"][0]
    assert applied > 8.0  # Coulomb at 200 um on this compliance: describing function 15.5 deg
    assert applied == pytest.approx(hard, abs=0.5)  # measured: 13.96 vs 14.00 deg at 2 Hz
    assert soft < applied - 3.0  # measured: 10.0 deg


@pytest.mark.parametrize("argv, why", [(["--points", "1"], "points = 1"), (["--periods", "0"], "--periods = 0"),
                                       (["--fmin", "30"], "fmin = 30 Hz in (0, 25) Hz on hand_unit_x"), (["--tol-deg", "-1"], "--tol-deg")])
def test_scenario_refuses_bad_input_before_any_work(tmp_path, capsys, argv, why):
    spec = importlib.util.spec_from_file_location("friction_models", ROOT / "scenarios" / "friction_models.py")
    mod = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(mod)
    out = tmp_path / "out"
    assert guarded(mod.main, argv + ["--out", str(out)]) == 2
    err = capsys.readouterr().err.strip()
    assert why in err and len(err.splitlines()) == 1
    assert not out.exists()


def test_lugre_with_stiff_bristles_lags_as_coulomb_through_the_applied_force_path(lin):
    """Bristles of 1e6 N/m deflect 1.5 um at 1.52 N, far below the 200 um stroke: LuGre is Coulomb friction."""
    f = lin.f_hz[:1]
    lin1 = FM.Linear(lin.scene, lin.h_m_per_n[:1], lin.gear_n_per_a, f)
    lugre = FM.measure_lag("hand_unit_x", F.LuGre(1e6, 1e3, 0.0, 1.52413, 1.52413, 1e-3), f, lin=lin1, periods=3)
    coul = FM.measure_lag("hand_unit_x", F.coulomb(1.52413), f, lin=lin1, periods=3)
    assert lugre["lag_deg"][0] == pytest.approx(coul["lag_deg"][0], abs=1.0)
