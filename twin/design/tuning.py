"""The controllers the twin's chapter-4 scenarios run: the thesis' recipe, and the recipe tuned for the twin.

The thesis' gains (section 4.2.1) and its Figure 4-2 read literally do not work on the twin (measured,
docs/controllers_on_the_twin.md): the moving-mass P gain makes an undamped 5.9 Hz magnet suspension that
reverses the force the actuator delivers below 5.9 Hz; adding the previous control effort unfiltered
makes the observer an integral loop of ~600 rad/s crossover, unstable (a pole at |z| = 1.026, 90 Hz on
the lumped model), which the saturated twin turns into a ~56 Hz limit cycle; and K_P,HU asks for the full 33 N at 800 um, more stroke than the magnet has below
~9 Hz. :class:`TwinTuning` keeps the thesis' structure (observer from the scene's nominal TF, double PI
in parallel, previous effort subtracted) and changes what the twin shows must change:

- the magnet's centring loop is a damped PD (``centring_hz``, ``centring_zeta``): a second-order
  high-pass on the delivered force, no reversal;
- the previous control effort goes through the observer's own Q (the textbook DOB);
- Q's corner and the observer's free gain (the thesis' Gain_2 / Gain_3) are chosen for the stroke.

The values were picked by grid scans on the twin with friction (centring 1.5-5.5 Hz at damping 0.7, Q corner
150-500 rad/s, observer gain 0.6-1, K_P,HU 0-0.4x the thesis'), judged only on the synthetic references of
:data:`TUNING_SEEDS` (largest worst-case reduction over the contract's signals with no end-stop hit);
the scenarios default to seed 0 and the tests judge on seeds never tuned on. ``oht-twin run tune_dobc``
(:mod:`twin.studies.tune_dobc`) reruns that search and ranks the grid.
"""
from __future__ import annotations

from dataclasses import dataclass, replace

import numpy as np

from controllers.constants import CONTROL_FORCE_CONSTANT_N_PER_A, CONTROL_MOVING_MASS_KG
from controllers.dobc import DOBC, THESIS_GAINS, DoublePI, PIGains
from controllers.lqg import LQGController, LQGWeights, design, lumped_plant
from controllers.lumped_model import transfer_function_311
from controllers.observer import discretize, observer_q, observer_tf
from controllers.shaped_dobc import ShapedDOBC
from controllers.stroke import AuthoritySettings
from twin.actuator import scene_actuator
from twin.design.filters import SHIPPED_FILTER, read_filter
from twin.design.lqg_plant import twin_plant
from twin.parameters import lumped_parameters
from twin.physics import Physics
from twin.scenes import home_qpos

#: the synthetic-reference seeds the twin tuning was chosen on (never used to judge it)
TUNING_SEEDS = (100, 101, 102)


@dataclass(frozen=True)
class TwinTuning:
    """DOBC / double-PI settings for the twin (SI).

    Attributes
    ----------
    centring_hz, centring_zeta : float
        Natural frequency [Hz] and damping ratio of the magnet's PD centring loop.
    q_rad_s : float
        Corner of the observer's low-pass Q [rad/s] (thesis: 150 / 80).
    observer_gain : float
        The observer's free gain, as a fraction of the exact inverse.
    kp_hu : float
        Hand-unit proportional gain of the DOBC's parallel PI [A/m] (thesis 6000). 0: on the tuning seeds
        600 A/m bought 2-5 points of reduction for ~0.5 mm more stroke, and the stroke is what binds.
    pid_kp_hu : float
        Hand-unit proportional gain of the double-PI baseline [A/m].
    moving_mass_kg : float
    """

    centring_hz: float = 4.0
    centring_zeta: float = 0.7
    q_rad_s: float = 300.0
    observer_gain: float = 0.6
    kp_hu: float = 0.0
    pid_kp_hu: float = 0.4 * THESIS_GAINS.kp_hu
    moving_mass_kg: float = CONTROL_MOVING_MASS_KG

    def __post_init__(self) -> None:
        for name in ("centring_hz", "centring_zeta", "q_rad_s", "observer_gain", "moving_mass_kg"):
            v = getattr(self, name)
            if not (np.isfinite(v) and v > 0):
                raise ValueError(f"twin tuning {name} = {v!r} must be > 0")

    def centring(self) -> tuple[float, float]:
        """Moving-mass ``kp_mm`` [A/m] and ``kd_mm`` [A s/m]: ``m w^2`` and ``2 zeta w m`` per 6.8 N/A."""
        w = 2 * np.pi * self.centring_hz
        m = self.moving_mass_kg
        return m * w * w / CONTROL_FORCE_CONSTANT_N_PER_A, 2 * self.centring_zeta * w * m / CONTROL_FORCE_CONSTANT_N_PER_A

    def gains(self, kp_hu: float) -> PIGains:
        kp_mm, kd_mm = self.centring()
        return PIGains(kp_hu, 0.0, kp_mm, 0.0, kd_mm)


TWIN_TUNING = TwinTuning()

#: the gentle DOBC's settings: a damped 3 Hz centring, a slower observer at a smaller share. Chosen on the linear
#: loop of ``scene_foup_xy`` (docs/robustness_families.md, "The gentle DOBC"): the hand unit within 1.3x on both
#: sides of the cut and within 1.1x below it (measured on 400 frequencies 1.29x / 1.05x, the twin DOBC's 1.44x /
#: 1.20x; on loop_sensitivity's 600 the gentle one's 1.07x sits at the yaw, 0.7 Hz), the deepest
#: 5-15 Hz cut among such points; then ζ 1.4 over 1.0 on seeds 0-4 of each kind and four records (less harm on
#: the records), and judged on seeds 5-9 and five other records
GENTLE_TUNING = TwinTuning(centring_hz=3.0, centring_zeta=1.4, q_rad_s=200.0, observer_gain=0.5)

#: the shaped DOBC's settings (:mod:`controllers.shaped_dobc`): the observer at gain 1 (the filter carries
#: the share) and a 2 Hz centring, which leaves the LP the band from 2 Hz up (measured on references 100-102:
#: LP optimum, worst FOUP peak change, -58 % with a 4 Hz centring and 12 Laguerre states, -62 % with 2 Hz or
#: 1 Hz and 16)
SHAPED_TUNING = TwinTuning(centring_hz=2.0, observer_gain=1.0)


#: the authority gain of the twin's controllers (the thesis' recipes run without): chosen on the tuning seeds of
#: every family (docs/stroke_governor.md): usage_on 0.6 took the twin DOBC's broadband FOUP median peak change
#: from +69 to +42 % and the shaped DOBC's from +147 to +2 %, for 0-5 points on joint-rings; 0.8 and 0.9 bought
#: less
TWIN_AUTHORITY = AuthoritySettings(usage_on=0.6, attack_s=0.05, release_s=2.0)


def _nominal(model):
    return transfer_function_311(lumped_parameters(model, "x", home_qpos(model)))


def thesis_dobc(model, axes: str, q_rad_s: float, method: str) -> DOBC:
    """The thesis' recipe: observer from the scene's lumped X1/F (eqs 4.1 / 4.7; Y mirrors X), the
    thesis' gains, the previous effort added unfiltered (Figure 4-2)."""
    dt = float(model.opt.timestep)
    return DOBC(dt, discretize(observer_tf(_nominal(model), q_rad_s), dt, method).sos, n_axes=len(axes))


def twin_observer(model, tuning: TwinTuning = TWIN_TUNING):
    """The twin DOBC's continuous observer (the scene's lumped X1/F inverted, Q corner and free gain of
    ``tuning``) [N per m] and its low-pass Q, before discretization."""
    observer = observer_tf(_nominal(model), tuning.q_rad_s)
    return observer * tuning.observer_gain, observer_q(observer, tuning.q_rad_s)


def twin_dobc(model, axes: str, method: str = "tustin", tuning: TwinTuning = TWIN_TUNING,
              gains: PIGains | None = None, dt: float | None = None,
              authority: AuthoritySettings | None = TWIN_AUTHORITY) -> DOBC:
    """The thesis' structure with :class:`TwinTuning`: damped centring, Q-filtered previous effort.

    Tustin by default. ZOH (``method="zoh"``) used to break the loop on ``foup_x`` (measured: hand-unit peak
    +74 to +83 % vs open loop, 25-29 end-stop hits): its sections' zeros were found by rooting the sampled
    numerator; with the zeros from the sampled state space it matches Tustin (``oht-twin run discretization``).
    ``gains`` replaces the tuning's PI gains (SI); ``dt`` [s] the sample period (default: the scene's step);
    ``authority`` the authority gain (None: the linear law behind the governor).
    """
    dt, tuning, do_sos, kw = _observer_and_actuator(model, axes, method, tuning, dt)
    gains = tuning.gains(tuning.kp_hu) if gains is None else gains
    return DOBC(dt, do_sos, n_axes=len(axes), gains=gains, authority=authority, **kw)


def _observer_and_actuator(model, axes: str, method: str, tuning: TwinTuning, dt: float | None = None):
    """What the twin DOBC and the shaped DOBC share: step [s], ``tuning`` with the scene's magnet mass, the
    discrete observer's sections, and the DOBC keywords (Q's sections, the scene's actuator)."""
    dt = float(model.opt.timestep) if dt is None else float(dt)
    act = scene_actuator(model, axes[0])
    tuning = replace(tuning, moving_mass_kg=act["moving_mass_kg"])
    observer, q_filter = twin_observer(model, tuning)
    kw = dict(q_sos=discretize(q_filter, dt, method).sos, moving_mass_kg=act["moving_mass_kg"],
              stroke_m=act["stroke_m"], current_limit_a=act["current_limit_a"])
    return dt, tuning, discretize(observer, dt, method).sos, kw


def twin_pid(model, axes: str, tuning: TwinTuning = TWIN_TUNING, gains: PIGains | None = None,
             authority: AuthoritySettings | None = TWIN_AUTHORITY) -> DoublePI:
    """The double-PI baseline with the twin's centring and hand-unit gain (or ``gains``), for the scene's
    actuator, with the authority gain ``authority``."""
    act = scene_actuator(model, axes[0])
    tuning = replace(tuning, moving_mass_kg=act["moving_mass_kg"])
    return DoublePI(float(model.opt.timestep), len(axes), tuning.gains(tuning.pid_kp_hu) if gains is None else gains,
                    current_limit_a=act["current_limit_a"], stroke_m=act["stroke_m"],
                    moving_mass_kg=act["moving_mass_kg"], authority=authority)


def twin_lqg(model, axes: str, weights=None, design_model: str = "twin"):
    """The LQG of :mod:`controllers.lqg` for the scene, all axes in one design, on the twin's own linearization
    (``design_model="twin"``, :func:`twin.design.lqg_plant.twin_plant`) or the axes' lumped models (``"lumped"``, uncoupled);
    the scene's actuator for the stroke governor and current limit; the twin tuning's centring is what the
    authority gain leaves it; the magnets' readings at home are the design's zero."""
    weights = LQGWeights() if weights is None else weights
    dt = float(model.opt.timestep)
    qpos = home_qpos(model)
    act = scene_actuator(model, axes[0])
    if design_model not in ("twin", "lumped"):
        raise ValueError(f"design model {design_model!r} must be twin or lumped")
    plant = (twin_plant(model, axes) if design_model == "twin" else
             lumped_plant([lumped_parameters(model, a, qpos) for a in axes], dt))
    physics = Physics.from_model(model)
    physics.reset_to_home()
    rest = [float(physics.stroke(a)) for a in axes]  # the magnets where the design's zero is
    centring = replace(TWIN_TUNING, moving_mass_kg=act["moving_mass_kg"]).centring()
    return LQGController(design(plant, weights), stroke_m=act["stroke_m"], current_limit_a=act["current_limit_a"],
                         moving_mass_kg=act["moving_mass_kg"], centring=centring, authority=TWIN_AUTHORITY,
                         magnet_rest_m=rest)


def twin_shaped_dobc(model, axes: str, shaping=None, method: str = "tustin", tuning: TwinTuning = SHAPED_TUNING,
                     authority: AuthoritySettings | None = TWIN_AUTHORITY):
    """:class:`controllers.shaped_dobc.ShapedDOBC` for the scene: the observer of :func:`twin_observer` at
    ``tuning`` (gain 1), its Q, the damped centring, the scene's actuator, stroke governor and authority gain
    (None: the linear law, as :mod:`twin.design.shaping` plans it), and the cancellation filter ``shaping``
    (default: the one shipped for ``scene_foup_xy``, :data:`twin.design.filters.SHIPPED_FILTER`)."""
    shaping = read_filter(SHIPPED_FILTER) if shaping is None else shaping
    dt, tuning, do_sos, kw = _observer_and_actuator(model, axes, method, tuning)
    return ShapedDOBC(dt, do_sos, shaping, n_axes=len(axes), gains=tuning.gains(0.0), authority=authority, **kw)


def twin_gentle_dobc(model, axes: str, method: str = "tustin",
                     authority: AuthoritySettings | None = TWIN_AUTHORITY) -> DOBC:
    """The twin DOBC at :data:`GENTLE_TUNING`: less reduction on joint rings, less harm on slow motion and on most
    records it was judged on, not on all (:func:`twin_dobc` with that tuning; docs/robustness_families.md).

    Parameters
    ----------
    model : mujoco.MjModel
        The scene (its lumped X1/F for the observer, its actuator for the governor).
    axes : str
        Controlled axes, ``"x"`` or ``"xy"``.
    method : str
        Discretization of the observer and Q (:func:`twin_dobc`).
    authority : AuthoritySettings or None
        The authority gain (None: the linear law behind the governor).
    """
    return twin_dobc(model, axes, method, tuning=GENTLE_TUNING, authority=authority)


#: the shipped controllers by the names the scenarios take: name -> builder ``(model, axes) -> controller``
SHIPPED = {"pid": twin_pid, "dobc": twin_dobc, "shaped_dobc": twin_shaped_dobc, "lqg": twin_lqg,
           "gentle_dobc": twin_gentle_dobc}
