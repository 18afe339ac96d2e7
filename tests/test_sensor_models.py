"""Position-sensor models (twin.sensors.PositionSensor) and their place in the closed loop: quantizer and
photodiode truths, the default loop unchanged, seeded noise, bad parameters refused."""
import numpy as np
import pytest
from scipy import signal

from twin.cli import main
from twin.closed_loop import run
from twin.design.tuning import twin_dobc
from twin.scenes import load_model
from twin.sensors import ENCODER_RESOLUTION_M, PositionSensor
from twin.studies import sensor_models

DT = 1e-4  # the loop's 10 kHz step


def _sweep(n=5000, amplitude_m=3e-4, seed=1):
    """A 3 Hz swing plus a random offset."""
    t = np.arange(n) * DT
    return amplitude_m * np.sin(2 * np.pi * 3 * t) + np.random.default_rng(seed).uniform(-1e-5, 1e-5)


@pytest.mark.parametrize("q", [0.1e-6, ENCODER_RESOLUTION_M, 20e-6])
def test_quantizer_error_is_bounded_by_half_a_count_and_uniform(q):
    """A hand unit moving steadily across 997.3 counts: the rounding error is uniform on [-q/2, q/2]."""
    x = q * (997.3 * np.arange(40000) / 40000 + np.random.default_rng(1).uniform(-5, 5))
    e = PositionSensor.encoder(q).measure(x, DT) - x
    assert np.max(np.abs(e)) <= q / 2 * (1 + 1e-9)
    assert np.sqrt(np.mean(e ** 2)) == pytest.approx(q / np.sqrt(12), rel=0.03)  # uniform: q / sqrt(12)
    counts, _ = np.histogram(e / q, bins=10, range=(-0.5, 0.5))
    assert np.all(np.abs(counts / counts.mean() - 1) < 0.15)  # flat within sampling scatter


@pytest.mark.parametrize("order,fc_hz", [(1, 200.0), (1, 1000.0), (2, 1000.0)])
def test_photodiode_noise_rms_is_density_times_root_noise_bandwidth(order, fc_hz):
    e_n = 10e-9  # [m/sqrt(Hz)]
    s = PositionSensor.quadrant_photodiode(e_n, fc_hz, order=order, adc_bits=None, seed=2)
    # NEB = integral of |H|^2: pi/2 f_c for first order (textbook), checked here against scipy's response too
    f = np.concatenate([[0.0], np.geomspace(1e-4 * fc_hz, 1e5 * fc_hz, 20001)])
    b, a = signal.butter(order, 2 * np.pi * fc_hz, analog=True)
    _, h = signal.freqs(b, a, worN=2 * np.pi * f)
    assert s.noise_equivalent_bandwidth_hz() == pytest.approx(np.trapezoid(np.abs(h) ** 2, f), rel=1e-4)
    if order == 1:
        assert s.noise_equivalent_bandwidth_hz() == pytest.approx(np.pi / 2 * fc_hz, rel=1e-12)
    n = s.noise(200_000, 1, DT)[:, 0]
    assert np.std(n) == pytest.approx(e_n * np.sqrt(s.noise_equivalent_bandwidth_hz()), rel=0.03)
    # white below the corner: the one-sided density there is e_n (aliasing adds < 2 % at f_c = fs / 10)
    fw, p = signal.welch(n, fs=1 / DT, nperseg=16384)
    band = (fw > 5) & (fw < fc_hz / 10)
    assert np.sqrt(np.mean(p[band])) == pytest.approx(e_n, rel=0.05)
    # the model's own error spectrum integrates to the same variance (Parseval)
    fg = np.linspace(0, 0.5 / DT, 20001)
    assert np.trapezoid(s.error_psd(fg, DT), fg) == pytest.approx(s.noise_rms_m() ** 2, rel=1e-6)


@pytest.mark.parametrize("order,phase_deg", [(1, -45.0), (2, -90.0)])
def test_photodiode_filter_is_3_db_down_at_its_corner_with_the_butterworth_phase(order, phase_deg):
    fc = 200.0
    s = PositionSensor.quadrant_photodiode(0.0, fc, order=order, adc_bits=None)
    t = np.arange(20000) * DT
    y = s.measure(np.sin(2 * np.pi * fc * t), DT)
    keep = t > 0.5  # past the transient
    basis = np.column_stack([np.sin(2 * np.pi * fc * t), np.cos(2 * np.pi * fc * t)])[keep]
    c, *_ = np.linalg.lstsq(basis, y[keep], rcond=None)
    assert 20 * np.log10(np.hypot(*c)) == pytest.approx(-3.0103, abs=0.03)
    assert np.degrees(np.arctan2(c[1], c[0])) == pytest.approx(phase_deg, abs=0.5)
    # unit DC gain at every corner, up to and past the loop's Nyquist (first-order hold)
    for corner in (1000.0, 5000.0, 20000.0):
        step = PositionSensor.quadrant_photodiode(0.0, corner, order=order, adc_bits=None).measure(np.ones(3000), DT)
        assert step[-1] == pytest.approx(1.0, abs=1e-9)


def _loop(n, **kw):
    model = load_model("foup_xy", friction=True)
    t = np.arange(n) * DT
    dist = np.column_stack([0.6 * np.sin(2 * np.pi * 6 * t), 0.5 * np.sin(2 * np.pi * 9 * t)])
    return run(model, dist, twin_dobc(model, "xy"), axes="xy", **kw)


FIELDS = ("hand_unit", "moving_mass", "control_current", "foup_acc")


def test_default_sensor_is_the_thesis_encoder_bit_for_bit():
    """sensor=None (the compiled loop as before the argument existed) and the encoder as a general sensor
    (Python loop; the compiled general path is held to the Python one below) give the same run, sample for
    sample; the main run of the study is this default."""
    a = _loop(1500)
    b = _loop(1500, sensor=PositionSensor.encoder(), compiled=False)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    np.testing.assert_array_equal(a.extra["measured_hand_unit"], b.extra["measured_hand_unit"])
    counts = a.extra["measured_hand_unit"] / ENCODER_RESOLUTION_M
    np.testing.assert_allclose(counts, np.round(counts), atol=1e-6)


def test_loop_reads_what_the_sensor_model_says_compiled_or_not():
    s = PositionSensor.quadrant_photodiode(30e-9, 1000.0, seed=5)
    a = _loop(1500, sensor=s)
    np.testing.assert_allclose(a.extra["measured_hand_unit"], s.measure(a.hand_unit, DT), rtol=0, atol=1e-15)
    b = _loop(1500, sensor=s, compiled=False)
    for f in FIELDS:
        np.testing.assert_array_equal(getattr(a, f), getattr(b, f))
    # the noise is in the loop: the current differs from the noiseless photodiode's
    c = _loop(1500, sensor=PositionSensor.quadrant_photodiode(0.0, 1000.0), compiled=False)
    assert np.std(b.control_current - c.control_current) > 1e-3


def test_same_seed_same_readings_other_seed_other_readings():
    x = _sweep(5000)
    make = lambda seed: PositionSensor.quadrant_photodiode(10e-9, 5000.0, order=2, seed=seed)  # noqa: E731
    np.testing.assert_array_equal(make(3).measure(x, DT), make(3).measure(x, DT))
    assert not np.array_equal(make(3).measure(x, DT), make(4).measure(x, DT))
    n = make(3).noise(5000, 2, DT)
    assert abs(np.corrcoef(n[:, 0], n[:, 1])[0, 1]) < 0.1  # axes independent


@pytest.mark.parametrize("kwargs,message", [
    (dict(quantum_m=-1e-6), "quantum_m"), (dict(noise_density_m_rthz=float("nan"), bandwidth_hz=1e3), "noise_density"),
    (dict(bandwidth_hz=0.0), "bandwidth_hz"), (dict(order=3, bandwidth_hz=1e3), "order"),
    (dict(noise_density_m_rthz=1e-8), "finite bandwidth"), (dict(range_m=-1.0), "range_m")])
def test_bad_sensor_parameters_are_refused_in_one_line(kwargs, message):
    with pytest.raises(ValueError, match=message) as info:
        PositionSensor("bad", **kwargs)
    assert "\n" not in str(info.value)


def test_bad_study_options_exit_2_before_any_work(tmp_path, capsys):
    with pytest.raises(ValueError, match="adc_bits"):
        PositionSensor.quadrant_photodiode(1e-8, 1e3, adc_bits=0)
    with pytest.raises(ValueError, match="PositionSensor"):
        _loop(10, sensor="encoder")
    for opt, value in (("--qpd-densities-nm", "-1"), ("--encoders-um", "abc"), ("--qpd-bandwidths-hz", "inf")):
        out = tmp_path / opt.strip("-")
        assert main(["run", "sensor_models", f"{opt}={value}", "--out", str(out)]) == 2
        err = capsys.readouterr().err
        assert opt in err and len(err.strip().splitlines()) == 1, err
        assert not out.exists()
    # a front end so far past the loop's rate that its sampled model overflows (exp(2 pi f dt)): refused, in one
    # line, before any run (at 0.79 MHz the noise still matches its RMS, measured: 1.1e-5 m both ways)
    out = tmp_path / "fast"
    assert main(["run", "sensor_models", "--qpd-bandwidths-hz", "1e9", "--out", str(out)]) == 2
    err = capsys.readouterr().err
    assert "a front-end corner of 1e+09 Hz is more than 7.96e+05 Hz at a 0.0001 s step" in err and not out.exists()


def test_the_main_controllers_encoder_given_in_um_is_run_once():
    """``--encoders-um 1.25,10`` reads 1.2499999999999999e-06 m: the 1.25 um encoder of the main run, not a second."""
    assert list(sensor_models.grid((1.25 * 1e-6, 10 * 1e-6), (), ())) == ["dobc_all_ideal", "dobc_ideal", "dobc",
                                                                          "dobc_encoder_10um"]
