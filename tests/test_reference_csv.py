"""OHT reference generator and the contract's CSV files."""
import numpy as np
import pytest

from sysid.conditioning import condition_reference, displacement_from_acceleration
from sysid.csvio import current_csv_text, read_current_csv, read_reference_csv, reference_csv_text, resample
from sysid.plant import InputError
from sysid.reference import oht_reference


def test_same_seed_same_profile_and_different_seeds_differ():
    t1, a1 = oht_reference(3)
    t2, a2 = oht_reference(3)
    _, a3 = oht_reference(4)
    np.testing.assert_array_equal(a1, a2)
    assert not np.allclose(a1, a3)
    assert a1.shape == (4000, 2) and t1[1] - t1[0] == pytest.approx(1e-3)


@pytest.mark.parametrize("seed", [19, 54])
def test_a_joint_on_the_last_samples_leaves_the_reference_finite(seed):
    """These seeds put a track joint on the profile's last samples, where its ring has not started yet (it
    was normalised by a zero peak, NaN). The taper zeroes the end, so the joint simply contributes nothing."""
    t, a = oht_reference(seed)
    assert np.all(np.isfinite(a))
    x = displacement_from_acceleration(a, t[1] - t[0])
    np.testing.assert_allclose(np.abs(np.cumsum(np.cumsum(a, 0), 0) * (t[1] - t[0]) ** 2).max(axis=0),
                               [800e-6, 480e-6], rtol=0.01)
    assert np.abs(x).max() > 0

def test_reference_is_testbed_playable_and_scaled_to_the_thesis_hand_unit_peak():
    t, a = oht_reference(11, duration_s=5.0)
    dt = t[1] - t[0]
    # exact second difference of a displacement that starts and ends at rest: zero mean, zero net velocity
    assert np.all(np.abs(a.mean(axis=0)) < 1e-9 * np.abs(a).max())
    v = np.cumsum(a, axis=0) * dt
    x = np.cumsum(v, axis=0) * dt
    assert np.all(np.abs(v[-1]) < 1e-9) and np.all(np.abs(x[-1]) < 1e-9 * np.abs(x).max())
    # X displacement peak 800 um (the thesis' open-loop hand unit), Y 0.6 of it
    np.testing.assert_allclose(np.abs(x).max(axis=0), [800e-6, 480e-6], rtol=0.01)
    # quiet before the vehicle starts (~0.3 s), broadband after: track-joint impacts up to 30 Hz
    assert np.abs(a[t < 0.05]).max() < 0.05 * np.abs(a).max()
    spec = np.abs(np.fft.rfft(a[:, 0]))
    f = np.fft.rfftfreq(len(a), dt)
    assert spec[(f > 10) & (f < 30)].sum() > 0.2 * spec[f < 30].sum()
    assert spec[f < 0.5].sum() < 0.02 * spec.sum()  # high-passed


@pytest.mark.parametrize("seed", [0, 7, 20261213])
def test_reference_displacement_lies_where_an_inertial_actuator_has_authority(seed):
    """Most of the displacement power at 5-15 Hz (the hand unit's suspension modes), under 15 % at 2-5 Hz:
    cancelling 800 um at 3 Hz would take 25 N and 70 mm of stroke on the twin, at 10 Hz 12 N and 3 mm."""
    t, a = oht_reference(seed)
    x = displacement_from_acceleration(a, t[1] - t[0])
    f = np.fft.rfftfreq(len(x), t[1] - t[0])
    power = np.abs(np.fft.rfft(x, axis=0)) ** 2
    share = lambda lo, hi: power[(f >= lo) & (f < hi)].sum(axis=0) / power.sum(axis=0)  # noqa: E731
    assert np.all(share(5.0, 15.0) > 0.7) and np.all(share(2.0, 5.0) < 0.25)


def test_displacement_of_a_sine_acceleration_is_minus_a_over_omega_squared():
    dt = 1e-3
    t = np.arange(0, 8.0, dt)
    w = 2 * np.pi * 5.0
    a = np.sin(w * t)
    x = displacement_from_acceleration(a, dt)
    mid = slice(2000, 6000)
    np.testing.assert_allclose(x[mid], -a[mid] / w**2, atol=0.01 / w**2)


def test_csv_round_trip_and_resampling(tmp_path):
    t, a = oht_reference(0, duration_s=2.0)
    p = tmp_path / "ref.csv"
    p.write_text(reference_csv_text(t, a))
    t2, a2, axes = read_reference_csv(p)
    assert axes == "xy"
    np.testing.assert_allclose(a2, a, rtol=1e-8, atol=1e-12)
    grid, a10 = resample(t2, a2, 1e-4)
    assert grid[1] == pytest.approx(1e-4) and grid[-1] == pytest.approx(t[-1])
    np.testing.assert_allclose(a10[::10], a2, atol=1e-12)
    q = tmp_path / "cur.csv"
    q.write_text(current_csv_text(t, a[:, :1]))
    _, c, axes = read_current_csv(q)
    assert axes == "x" and c.shape == (len(t), 1)
    # a current at rest (-0.0 from a sign flip, as a learnt current's rest window gives) is written as 0
    assert current_csv_text(np.array([-0.1, 0.0]), np.array([[-0.0], [1.5]])).splitlines()[1:] == ["-0.1,0", "0,1.5"]


def _write(tmp_path, text):
    p = tmp_path / "bad.csv"
    p.write_text(text)
    return p


def _good_rows(n=2000, dt=1e-3):
    return "\n".join(f"{k * dt:.6f},{np.sin(k * dt * 20):.6f}" for k in range(n))


@pytest.mark.parametrize("text,needle", [
    ("time_s,acc_z_mps2\n" + _good_rows(), "header"),
    ("time_s\n" + "\n".join(str(k * 1e-3) for k in range(2000)), "header"),
    ("time_s,acc_x_mps2\n" + _good_rows().replace("0.050000,", "0.050000,abc,", 1), "values"),
    ("time_s,acc_x_mps2\n" + _good_rows().replace("0.050000,", "0.050000,1e", 1), "not numeric"),
    ("time_s,acc_x_mps2\n" + _good_rows(10), "samples"),
    ("time_s,acc_x_mps2\n" + _good_rows(500), "lasts"),
    ("", "empty"),
])
def test_malformed_reference_csv_is_refused_with_one_line(tmp_path, text, needle):
    p = _write(tmp_path, text)
    with pytest.raises(InputError) as err:
        read_reference_csv(p)
    msg = str(err.value)
    assert "\n" not in msg and str(p) in msg and needle in msg


def test_non_finite_non_uniform_and_decreasing_time_are_refused(tmp_path):
    rows = _good_rows().splitlines()
    nan = rows.copy()
    nan[100] = "0.100000,nan"
    non_uniform = rows.copy()
    non_uniform[100] = "0.100400,0.5"
    backwards = rows.copy()
    backwards[100] = "0.098000,0.5"
    for body, needle in ((nan, "not finite"), (non_uniform, "not uniform"), (backwards, "increasing")):
        p = _write(tmp_path, "time_s,acc_x_mps2\n" + "\n".join(body))
        with pytest.raises(InputError, match=needle):
            read_reference_csv(p)


def test_daq_timestamps_with_jitter_and_rounding_are_read_on_their_uniform_base(tmp_path):
    """A 2048 Hz record logged to the microsecond (steps of 488 and 489 us) and a 1 kHz record with +-1 us of
    timestamp jitter are uniform records: read, with the times put back on the base fitted to them."""
    rng = np.random.default_rng(0)
    n = 4096
    for times, step in ((np.round(np.arange(n) / 2048.0, 6), 1 / 2048.0),
                        (12.3 + np.arange(n) * 1e-3 + rng.uniform(-1e-6, 1e-6, n), 1e-3)):
        body = "\n".join(f"{float(t)!r},{np.sin(20 * t):.6f}" for t in times)
        t, a, _ = read_reference_csv(_write(tmp_path, "time_s,acc_x_mps2\n" + body))
        np.testing.assert_allclose(np.diff(t), step, rtol=1e-5)
        assert np.ptp(np.diff(t)) < 1e-12 and abs(t[0] - times[0]) < 0.05 * step and a.shape == (n, 1)


def test_jitter_up_to_the_stated_share_of_a_period_passes_and_exact_times_are_kept_to_the_bit(tmp_path):
    """Every timestamp within 0.04 of a period of the base (steps then differ by up to 0.08): read. Times that
    lie on the base already come back as read."""
    rng = np.random.default_rng(1)
    k = np.arange(3000)
    for times, kept in ((k * 1e-3 + rng.uniform(-4e-5, 4e-5, k.size), False), (k / 1000.0, True)):
        body = "\n".join(f"{float(t)!r},{np.sin(20 * t):.6f}" for t in times)
        t, _, _ = read_reference_csv(_write(tmp_path, "time_s,acc_x_mps2\n" + body))
        if kept:
            assert t.tobytes() == times.tobytes()
        else:
            assert np.ptp(np.diff(t)) < 1e-12


def test_a_dropped_sample_is_refused_naming_its_line(tmp_path):
    rows = _good_rows().splitlines()
    del rows[1000]  # the sample at 1.000 s: every later time is one period late
    with pytest.raises(InputError, match=r"not uniform: step 0\.002 s to line 1002 \(t = 1\.001 s\)"):
        read_reference_csv(_write(tmp_path, "time_s,acc_x_mps2\n" + "\n".join(rows)))


def test_a_clock_that_jumps_or_one_timestamp_off_its_place_is_refused_naming_its_line(tmp_path):
    """Every time from 0.5 s on 0.4 ms late (a logger's clock reset): no one step is a dropped sample (1.4 periods
    is within the step check's 0.5), but the times before and after lie on two bases; the message names the jump and
    the line, where before it blamed line 2 for lying off the averaged base. One timestamp off its place, the next
    back on it, is named as that line; a rate that drifts is still named as a drift."""
    def record(times):
        return _write(tmp_path, "time_s,acc_x_mps2\n" + "".join(f"{x:.7f},{np.sin(20 * x):.6g}\n" for x in times))

    t = np.arange(3000) / 1000.0
    late = t + np.where(t >= 0.5, 4e-4, 0.0)
    with pytest.raises(InputError, match=r"the clock jumps by \+0\.4 ms \(\+0\.40 sample periods\) to line 502 "
                                         r"\(t = 0\.5004 s\)"):
        read_reference_csv(record(late))
    # one timestamp 0.15 ms late, the next back on its place: that line, not a jump of the clock
    one = t.copy()
    one[1500] += 1.5e-4
    with pytest.raises(InputError, match=r"line 1502 \(t = 1\.50015 s\) is \+0\.15 sample periods off its "
                                         r"neighbours' steps of 0\.001 s: a timestamp written wrong"):
        read_reference_csv(record(one))
    # the first timestamp off names line 2 (the first data line); two neighbours jittered within what each may be
    # (-0.02 and +0.04 periods) are read
    first = t.copy()
    first[0] += 3e-4
    with pytest.raises(InputError, match=r"line 2 \(t = 0\.0003 s\) is \+0\.30 sample periods off"):
        read_reference_csv(record(first))
    pair = t.copy()
    pair[1499] -= 2e-5
    pair[1500] += 4e-5
    read_reference_csv(record(pair))
    with pytest.raises(InputError, match="the rate drifts"):
        read_reference_csv(record(t * (1 + 2e-4 * t / 3.0)))


def test_samples_dropped_at_regular_intervals_are_refused_as_two_step_lengths(tmp_path):
    """Every third sample missing: steps of 1 and 2 periods alternate, as many of each, so the median step is
    neither and no one step stands out from it; the message names both steps and the first line where the pattern
    shows (before, it blamed line 2 for lying off an averaged time base)."""
    rows = [r for k, r in enumerate(_good_rows().splitlines()) if k % 3 != 2][:1001]  # 500 steps of each
    with pytest.raises(InputError, match=r"not uniform: steps of 0\.001 s and 0\.002 s both occur \(the first such "
                                         r"step to line 4, t = 0\.003 s\): samples dropped at regular intervals"):
        read_reference_csv(_write(tmp_path, "time_s,acc_x_mps2\n" + "\n".join(rows)))


def test_a_record_lasts_its_samples_over_its_rate(tmp_path):
    """1000 samples at 1 kHz (last time 0.999 s) last 1 s, as the reference generator counts its duration (4000
    samples for 4 s); 999 do not. Such a record is also long enough for the default 1 Hz conditioning."""
    t, a, _ = read_reference_csv(_write(tmp_path, "time_s,acc_x_mps2\n" + _good_rows(1000)))
    assert len(t) == 1000
    assert condition_reference(t, a).acc.shape == (1000, 1)
    with pytest.raises(InputError, match=r"lasts 0\.999 s \(999 samples at 1000 Hz\)"):
        read_reference_csv(_write(tmp_path, "time_s,acc_x_mps2\n" + _good_rows(999)))


def test_a_byte_order_mark_and_blank_lines_are_a_spreadsheets_and_lines_keep_their_numbers(tmp_path):
    rows = _good_rows().splitlines()
    p = tmp_path / "excel.csv"
    p.write_bytes(("\ufefftime_s,acc_x_mps2\n\n" + "\n".join(rows)).encode("utf-8"))
    t, _, axes = read_reference_csv(p)
    assert axes == "x" and len(t) == len(rows)
    rows[500] = rows[500].split(",")[0] + ",nan"  # file line 503: the header, a blank line, then rows
    p.write_text("time_s,acc_x_mps2\n\n" + "\n".join(rows))
    with pytest.raises(InputError, match="line 503 column acc_x_mps2 is not finite"):
        read_reference_csv(p)


def test_a_comment_in_another_code_page_is_a_comment_and_a_data_line_in_one_is_named(tmp_path):
    """A logger's comment holding a Windows-1252 dash (byte 0x96) is skipped as any comment; the same byte in a
    data line is refused naming that line, not as a byte offset into the file."""
    rows = _good_rows().splitlines()
    p = tmp_path / "cp1252.csv"
    p.write_bytes(b"# site A \x96 rail 3\n" + ("time_s,acc_x_mps2\n" + "\n".join(rows)).encode())
    t, _, axes = read_reference_csv(p)
    assert axes == "x" and len(t) == len(rows)
    rows[10] = rows[10] + "\u2013"  # an en dash, 0x96 in Windows-1252
    p.write_bytes(("time_s,acc_x_mps2\n" + "\n".join(rows[:10])).encode() + b"\n" + rows[10].encode("cp1252")
                  + ("\n" + "\n".join(rows[11:])).encode())
    with pytest.raises(InputError, match="line 12 is not UTF-8 text"):
        read_reference_csv(p)


def test_a_sample_beyond_any_hand_units_acceleration_is_refused_saying_when(tmp_path):
    """One corrupt sample (1e300 m/s^2, which conditioning would overflow on) is refused with its time."""
    rows = _good_rows().splitlines()
    rows[500] = rows[500].split(",")[0] + ",1e300"
    with pytest.raises(InputError, match=r"acc_x_mps2 reaches 1e\+300 m/s\^2 at t = 0.5 s, beyond any hand unit's"):
        read_reference_csv(_write(tmp_path, "time_s,acc_x_mps2\n" + "\n".join(rows)))


def test_quoted_fields_a_trailing_comma_and_the_headers_case_are_an_exporters(tmp_path):
    rows = [f'"{k * 1e-3:.6f}","{np.sin(k * 0.02):.6f}",' for k in range(2000)]
    t, a, axes = read_reference_csv(_write(tmp_path, '"Time_s","ACC_X_mps2",\n' + "\n".join(rows)))
    assert axes == "x" and a.shape == (2000, 1) and t[1] == pytest.approx(1e-3)
    with pytest.raises(InputError, match="fields must be separated by commas"):
        read_reference_csv(_write(tmp_path, "time_s;acc_x_mps2\n" + "\n".join(r.replace(",", ";") for r in rows)))


def test_a_record_in_g_is_refused_with_the_conversion_named(tmp_path):
    rows = [f"{k * 1e-3:.6f},{0.01 * np.sin(k * 0.02):.6f}" for k in range(2000)]
    with pytest.raises(InputError, match=r"got 'time_s,acc_x_g'; a record in g: multiply by 9.81 and name the "
                                         r"columns acc_x_mps2"):
        read_reference_csv(_write(tmp_path, "time_s,acc_x_g\n" + "\n".join(rows)))


@pytest.mark.parametrize("header,hint", [
    ("time_s\tacc_x_mps2", "separated by commas, not tabs"),
    ("time_ms,acc_x_mps2", "time in ms: divide it by 1000 and name the column time_s"),
    ("time_s,acc_x_mps2,acc_y_mps2,acc_z_mps2", r"a column past acc_y_mps2 \(acc_z_mps2\): the twin has X and Y"),
    ("time [s],acc_x [m/s^2]", r"the units are in the names \(time_s in s, acc_x_mps2 in m/s\^2\)"),
    ("time_s,acc_y_mps2,acc_x_mps2", "the same columns in this order: time_s,acc_x_mps2,acc_y_mps2"),
    ("acc_x_mps2,time_s", "the same columns in this order: time_s,acc_x_mps2"),
])
def test_a_header_a_logger_writes_is_refused_saying_what_to_change(tmp_path, header, hint):
    """Headers a new user's DAQ exported, each refused in one line that says what to change."""
    sep = "\t" if "\t" in header else ","
    n = len(header.split(sep))
    rows = "\n".join(sep.join([f"{k * 1e-3:.6f}"] + [f"{np.sin(k * 0.02 + c):.6f}" for c in range(n - 1)])
                     for k in range(2000))
    with pytest.raises(InputError, match=hint):
        read_reference_csv(_write(tmp_path, header + "\n" + rows))


def test_comment_lines_are_skipped_and_a_dead_channel_is_refused(tmp_path):
    rows = [f"{k * 1e-3:.6f},{np.sin(k * 0.02):.6f},0" for k in range(2000)]
    text = "# logger v2, channel 3 unplugged\ntime_s,acc_x_mps2,acc_y_mps2\n# start\n" + "\n".join(rows)
    with pytest.raises(InputError, match=r"acc_y_mps2 holds 0 m/s\^2 throughout: a dead channel\?"):
        read_reference_csv(_write(tmp_path, text))
    t, a, axes = read_reference_csv(_write(tmp_path, text.replace(",0\n", "\n").replace(",acc_y_mps2", "")[:-2]))
    assert axes == "x" and a.shape[1] == 1 and len(t) > 1900


def test_timestamps_rounded_to_their_last_digit_are_read_and_a_drifting_rate_is_not(tmp_path):
    """Timestamps a logger rounds to its last digit are read on their base: 2048 Hz and 4 kHz written to 4 decimals
    (off by up to 0.10 / 0.20 periods by rounding alone), 2048 Hz in exponent form. Refused: the same 2048 Hz with a
    dropped sample, a rate that drifts by 0.2 periods (written to 4 decimals too), and 7 kHz at 4 decimals (0.3
    periods of rounding, too coarse to check), saying to write more digits."""
    k = np.arange(8000)

    def csv(times, fmt):
        return _write(tmp_path, "time_s,acc_x_mps2\n" + "\n".join(f"{t:{fmt}},{np.sin(20 * t):.6f}" for t in times))

    for fs, fmt in ((2048.0, ".4f"), (4000.0, ".4f"), (2048.0, ".4e")):
        t, _, _ = read_reference_csv(csv(k / fs, fmt))
        np.testing.assert_allclose(np.diff(t), 1 / fs, rtol=1e-4)
    with pytest.raises(InputError, match="a dropped sample"):
        read_reference_csv(csv(np.delete(k, 3000) / 2048.0, ".4f"))
    drift = k / 2048.0 * (1 + 2e-4 * np.sin(np.pi * k / k[-1]))
    with pytest.raises(InputError, match="the rate drifts"):
        read_reference_csv(csv(drift, ".4f"))
    with pytest.raises(InputError, match=r"if no sample is missing, its timestamps are written to 0\.0001 s, too "
                                         r"coarse to check at this rate: write them with more digits"):
        read_reference_csv(csv(k / 7000.0, ".4f"))


def test_a_header_numpy_writes_as_a_comment_is_the_header(tmp_path):
    """``np.savetxt(..., header="time_s,acc_x_mps2", delimiter=",")`` writes ``# time_s,acc_x_mps2`` first."""
    p = tmp_path / "savetxt.csv"
    t = np.arange(2000) * 1e-3
    np.savetxt(p, np.column_stack([t, np.sin(20 * t)]), delimiter=",", header="time_s,acc_x_mps2")
    back_t, a, axes = read_reference_csv(p)
    assert axes == "x" and a.shape == (2000, 1) and back_t[1] == pytest.approx(1e-3)
