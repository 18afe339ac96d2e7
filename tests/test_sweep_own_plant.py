"""The sweep on a plant a user writes from the README's interface list: the plain ``advance(current)`` suffices
where every copy is active, and a plant that misbehaves (bad limits, wrong shapes, a reading gone bad) is refused
in one line before a current is set from it. Where the measurement is weaker than asked, the result says where.
The fit takes a structure of the user's own, (zero pairs, pole pairs), besides the thesis' equations."""
import control
import numpy as np
import pytest

from sysid.fit import fit_transfer_function
from sysid.linear_plant import LinearPlant
from sysid.plant import InputError
from sysid.sweep import frequency_grid, sweep

DT = 1e-3
#: a 6 Hz mode, 3 % damping, 1 mm/A at DC: the user's own plant
MODE = control.tf([1e-3 * (2 * np.pi * 6) ** 2], [1.0, 2 * 0.03 * 2 * np.pi * 6, (2 * np.pi * 6) ** 2])


class Minimal:
    """A plant written from the README's list alone: one copy, ``advance(current)`` with no ``copies``."""

    dt, inputs, outputs, max_parallel = DT, ("coil",), ("y",), 1

    def __init__(self, limits=((-2.0, 2.0),), bad_at: int | None = None, shape=None, scale: float = 1.0):
        self.inner = LinearPlant(MODE, DT, ["coil"], ["y"])
        self.input_limits = np.asarray(limits, dtype=float)
        self.bad_at, self.shape, self.k, self.scale = bad_at, shape, 0, scale

    def reset(self, n: int = 1) -> None:
        self.inner.reset(n)
        self.k = 0

    def advance(self, current_a):
        y = self.scale * self.inner.advance(current_a)
        if self.bad_at is not None and self.k <= self.bad_at < self.k + y.shape[1]:
            y[0, self.bad_at - self.k, 0] = np.nan  # one reading gone bad, once
        self.k += y.shape[1]
        return y.reshape(self.shape(y)) if self.shape else y


def test_a_one_copy_plant_without_copies_is_swept_and_its_mode_found():
    f = frequency_grid(2.0, 12.0, 0.5)
    res = sweep(Minimal(), f, input="coil", output="y", target_amplitude=1e-4, progress=False)
    want = control.frequency_response(MODE, 2 * np.pi * f).complex.ravel()
    # the ZOH's half-sample delay is a phase, not a magnitude: within 1 % at 1 kHz below 12 Hz (measured 0.4 %)
    np.testing.assert_allclose(np.abs(res.response), np.abs(want), rtol=0.01)
    assert res.meta["unsettled_hz"] == [] and res.meta["at_current_limit_hz"] == []


@pytest.mark.parametrize("plant, why", [
    (Minimal(bad_at=3000), r"non-finite y \(nan\) at [0-9.]+ Hz"),
    (Minimal(limits=((0.0, 2.0),)), r"limits \[0, 2\] A must straddle zero"),
    (Minimal(limits=(-2.0, 2.0)), r"input_limits must be \(inputs=1, 2\)"),
    (Minimal(shape=lambda y: y.shape[:2]), r"readings of shape \(1, [0-9]+\)"),
    # readings 1e200 too large: the current for 100 um would be ~1e-204 A, and in a few decades zero
    (Minimal(scale=1e200), r"asks [0-9.e-]+ A for the 0.0001 target amplitude, under the 1e-12 A any coil driver"),
], ids=["nan", "unipolar", "flat_limits", "shape", "huge_readings"])
def test_a_misbehaving_plant_is_refused_in_one_line(plant, why):
    with pytest.raises(InputError, match=why) as err:
        sweep(plant, frequency_grid(2.0, 12.0, 0.5), input="coil", output="y", target_amplitude=1e-4, progress=False)
    assert "\n" not in str(err.value)


def test_frequencies_at_the_current_limit_and_unsettled_ones_are_named():
    """A 1 mA limit cannot give 1 mm below the mode (at most 1 um there); an undamped mode never settles."""
    f = frequency_grid(2.0, 5.0, 1.0)
    capped = sweep(LinearPlant(MODE, DT, ["coil"], ["y"], input_limits=[[-1e-3, 1e-3]]), f, input="coil",
                   output="y", target_amplitude=1e-3, progress=False)
    assert capped.meta["at_current_limit_hz"] == f.tolist()
    undamped = control.tf([1.0], [1.0, 0.0, (2 * np.pi * 6) ** 2]) * control.tf([1.0], [0.01, 1.0])
    res = sweep(LinearPlant(undamped, DT, ["coil"], ["y"]), f, input="coil", output="y", target_amplitude=1e-4,
                max_settle_s=1.0, progress=False)
    assert res.meta["unsettled_hz"] and set(res.meta["unsettled_hz"]) <= set(f.tolist())


def _pair(f_hz: float, zeta: float) -> control.TransferFunction:
    w = 2 * np.pi * f_hz
    return control.tf([1.0, 2 * zeta * w, w * w], [1.0])


@pytest.mark.parametrize("structure, zeros, poles", [((0, 1), [], [(6.0, 0.03)]),
                                                     ((1, 3), [(9.0, 0.02)], [(5.0, 0.03), (12.0, 0.02), (30.0, 0.05)])],
                         ids=["one_mode", "three_modes"])
def test_a_structure_of_your_own_recovers_the_modes_you_built(structure, zeros, poles):
    """Any (zero pairs, pole pairs): the natural frequencies back to 0.1 % and the damping to 2 % on an exact
    response (measured: 1e-5 and 1e-4), whichever order the frequencies come in."""
    num, den = control.tf([1.0], [1.0]), control.tf([1.0], [1.0])
    for f, z in zeros:
        num = num * _pair(f, z)
    for f, z in poles:
        den = den * _pair(f, z)
    plant = control.tf(num.num[0][0], den.num[0][0])
    f_hz = np.arange(1.0, 45.0, 0.25)
    h = control.frequency_response(plant, 2 * np.pi * f_hz).complex.ravel()
    fit = fit_transfer_function(f_hz[::-1], h[::-1], structure)
    assert fit.structure == f"{structure[0]}/{structure[1]}" and fit.rms_db < 0.01
    np.testing.assert_allclose(fit.poles_hz, [f for f, _ in poles], rtol=1e-3)
    np.testing.assert_allclose(fit.zeros_hz, [f for f, _ in zeros], rtol=1e-3)
    zeta = [a / np.hypot(w, np.sqrt(2) * a) for a, w in fit.pole_pairs]
    np.testing.assert_allclose(zeta, [z for _, z in poles], rtol=0.02)


@pytest.mark.parametrize("structure, why", [((3, 2), "zero pairs <= pole pairs"), ("3.3", "unknown fit structure"),
                                            ("12", "unknown fit structure"), ((1,), "must be a thesis equation"),
                                            ((1.5, 2), "whole numbers"), ((True, 2), "whole numbers")])
def test_a_structure_that_cannot_be_fitted_is_refused(structure, why):
    f = np.arange(1.0, 20.0, 0.5)
    with pytest.raises(InputError, match=why):
        fit_transfer_function(f, np.ones_like(f), structure)
    with pytest.raises(InputError, match="appears twice"):
        fit_transfer_function(np.r_[f, 3.0], np.ones(f.size + 1), "3.2")


def test_a_sweep_that_starts_on_a_resonance_holds_the_target_amplitude_there():
    """A pilot from rest on a 2 %-damped mode sees a response still building up; set from its gain, the current
    drove the mode to 8.4x the target (measured). The pilot now waits until two periods agree: 1.03x (measured)."""
    w = 2 * np.pi * 6.0
    mode = control.tf([1e-3 * w * w], [1.0, 2 * 0.02 * w, w * w])
    res = sweep(LinearPlant(mode, DT, ["coil"], ["y"]), frequency_grid(6.0, 8.0, 0.2), input="coil", output="y",
                target_amplitude=2e-4, progress=False)
    assert res.output_amplitude[0] / 2e-4 < 1.1
    want = control.frequency_response(mode, 2 * np.pi * res.f_hz).complex.ravel()
    np.testing.assert_allclose(np.abs(res.response), np.abs(want), rtol=0.03)  # measured 1.3 %: the ZOH


class DeadZone(Minimal):
    """The user's plant behind a coil driver with a 50 mA dead zone and a 1 A limit: a small pilot sees less gain."""

    def __init__(self):
        super().__init__(limits=((-1.0, 1.0),))

    def advance(self, current_a):
        u = np.asarray(current_a, dtype=float)
        return super().advance(np.sign(u) * np.maximum(np.abs(u) - 0.05, 0.0))


def test_a_pilot_that_sees_too_little_gain_has_its_current_set_again_even_from_the_limit():
    """The 0.1 A pilot sees 0.39 of the gain (the dead zone's describing function), so the current it asks for is
    capped at the 1 A limit and drives 1.75x the target; settled there, the current is set again from that gain,
    downwards, and the output lands on the target (measured 1.006; kept at the limit: 1.76x)."""
    res = sweep(DeadZone(), [2.0, 2.5], input="coil", output="y", target_amplitude=6e-4, progress=False)
    assert res.meta["current_reset_hz"] == [2.0] and res.meta["at_current_limit_hz"] == []
    assert np.all(np.abs(res.output_amplitude / 6e-4 - 1.0) < 0.1)


@pytest.mark.parametrize("change,needle", [
    (lambda p: setattr(p, "dt", 0.0), r"plant dt 0\.0 s must be finite and > 0"),
    (lambda p: setattr(p, "dt", -1e-3), r"plant dt -0\.001 s must be finite and > 0"),
    (lambda p: setattr(p, "dt", "1 ms"), r"plant dt '1 ms' must be a number"),
    (lambda p: setattr(p, "max_parallel", 0), r"plant max_parallel 0 must be a whole number >= 1"),
])
def test_a_plant_whose_sample_period_or_copies_make_no_sense_is_refused(change, needle):
    plant = Minimal()
    change(plant)
    with pytest.raises(InputError, match=needle):
        sweep(plant, [2.0, 3.0], input="coil", output="y", target_amplitude=1e-4, progress=False)


def test_a_plant_missing_part_of_the_interface_is_refused_naming_it():
    class Half:
        dt, inputs, outputs = DT, ("coil",), ("y",)

        def reset(self, n=1):
            pass

    with pytest.raises(InputError, match=r"plant Half has no max_parallel, input_limits, advance: a plant needs"):
        sweep(Half(), [2.0, 3.0], input="coil", output="y", target_amplitude=1e-4, progress=False)
