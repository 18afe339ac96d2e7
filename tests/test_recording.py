"""Rerun recordings: the contract's entity tree, open and closed loop overlaid, a file `rerun rrd verify` accepts."""
import subprocess
import sys

import numpy as np
import rerun as rr

from conftest import run_cli
from controllers.dobc import DoublePI
from twin import recording
from twin.cli import has_display, rerun_executable
from twin.closed_loop import Run, run
from twin.recording import minmax_decimate, write_recording
from twin.scenes import load_model


def test_recording_of_open_and_closed_loop_verifies(tmp_path, monkeypatch):
    logged = []  # (entity, archetype) of every rr.log call, to read back what the viewer is told
    real_log = recording.rr.log
    monkeypatch.setattr(recording.rr, "log", lambda entity, arch, **kw: (logged.append((entity, arch)),
                                                                         real_log(entity, arch, **kw))[1])
    t = np.arange(3000) * 1e-4
    dist = np.column_stack([0.5 * np.sin(2 * np.pi * 6 * t), 0.3 * np.sin(2 * np.pi * 8 * t)])
    model = load_model("foup_xy", friction=True)
    runs = {"open_loop": run(model, dist, None, axes="xy", pose_every=100),
            "pid": run(model, dist, DoublePI(1e-4, 2), axes="xy", pose_every=100)}
    path = write_recording(tmp_path / "recording.rrd", runs, title="test", model=model,
                           poses=runs["pid"].extra["poses"])
    assert path.stat().st_size > 10000 and not list(tmp_path.glob(".*.tmp"))
    rerun = rerun_executable()
    assert rerun is not None, "the rerun CLI that rerun-sdk installs is missing"
    verify = subprocess.run([rerun, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    listing = subprocess.run([rerun, "rrd", "stats", str(path)], capture_output=True, text=True)
    assert listing.returncode == 0
    for entity in ("/hand_unit/x/open_loop", "/hand_unit/y/pid", "/foup/acc/x/pid", "/control_vca/y/stroke/pid",
                   "/control_vca/x/stroke/limit_hi", "/control_vca/x/current/pid", "/disturbance/y/open_loop",
                   "/world/hand_unit", "/world/tendons"):
        assert entity + ":" in listing.stdout, entity
    # every signal's line (all but the end stops) is drawn min/max when the viewer zooms out, so that it shows
    # the peaks rather than their average
    lines = {e: a for e, a in logged if isinstance(a, rr.SeriesLines)}
    signals = [e for e in lines if not e.split("/")[-1].startswith("limit_")]
    assert len(signals) == 2 * 2 * 5  # runs x axes x (hand unit, stroke, current, disturbance, FOUP)
    for entity in signals:
        policy = lines[entity].aggregation_policy
        assert policy is not None and policy.pa_array.to_pylist() == [rr.components.AggregationPolicy.MinMax.value], \
            entity


def test_view_refuses_what_is_not_a_recording(tmp_path, capfd):
    r = run_cli(capfd, "view", tmp_path / "missing.rrd")
    assert r.returncode == 2 and "missing.rrd: no such recording file" in r.stderr
    (tmp_path / "notes.txt").write_text("not a recording\n")
    r = run_cli(capfd, "view", tmp_path / "notes.txt")
    assert r.returncode == 2 and "not an .rrd" in r.stderr
    for name, data in (("empty.rrd", b""), ("bytes.rrd", bytes(range(200)))):  # an empty file, another renamed
        (tmp_path / name).write_bytes(data)
        r = run_cli(capfd, "view", tmp_path / name, "--web")
        assert r.returncode == 2 and "not a rerun recording" in r.stderr and r.stderr.count("\n") == 1
    (tmp_path / "r.rrd").write_bytes(b"RRF2\0")
    r = run_cli(capfd, "view", tmp_path / "r.rrd", "--web", "--bind", "bogus_host")
    assert r.returncode == 2 and "--bind 'bogus_host' must be an IP address" in r.stderr and r.stderr.count("\n") == 1


def test_view_without_a_display_says_so_in_one_line_and_suggests_web(tmp_path, capfd, monkeypatch):
    rec = tmp_path / "r.rrd"
    rec.write_bytes(b"RRF2\0")
    monkeypatch.delenv("DISPLAY", raising=False)
    monkeypatch.delenv("WAYLAND_DISPLAY", raising=False)
    monkeypatch.setattr(sys, "platform", "linux")
    r = run_cli(capfd, "view", rec)
    assert r.returncode == 2 and "no display" in r.stderr and "--web" in r.stderr and r.stderr.count("\n") == 1


def test_both_viewers_listen_on_loopback_unless_told_otherwise(tmp_path, capfd, monkeypatch):
    rec = tmp_path / "r.rrd"
    rec.write_bytes(b"RRF2\0")
    calls = []
    monkeypatch.setattr(subprocess, "call", lambda cmd: calls.append(cmd) or 0)
    monkeypatch.setenv("DISPLAY", ":0")
    for argv in (["view", rec], ["view", rec, "--web"], ["view", rec, "--web", "--bind", "0.0.0.0"]):
        assert run_cli(capfd, *argv).returncode == 0
    binds = [c[c.index("--bind") + 1] for c in calls]
    assert binds == ["127.0.0.1", "127.0.0.1", "0.0.0.0"]
    assert "--web-viewer" not in calls[0] and "--web-viewer" in calls[1]


def test_a_display_is_found_on_x11_wayland_and_desktop_platforms():
    assert not has_display({}, "linux")
    assert has_display({"DISPLAY": ":0"}, "linux") and has_display({"WAYLAND_DISPLAY": "wayland-0"}, "linux")
    assert has_display({}, "darwin") and has_display({}, "win32")


def test_minmax_decimation_keeps_every_buckets_extremes():
    """Per bucket the smallest and the largest sample survive at their own times, in time order; so the global
    extremes do, and a bucket of 10 keeps at most 2 of 10 samples."""
    rng = np.random.default_rng(5)
    t = np.arange(10_007) * 1e-4
    x = rng.normal(size=t.size) + np.sin(2 * np.pi * 3 * t)
    td, xd = minmax_decimate(t, x, 10)
    assert np.all(np.diff(td) > 0) and len(td) <= 2 * (len(t) // 10 + 1)
    assert xd.max() == x.max() and xd.min() == x.min()
    kept = dict(zip(td.tolist(), xd.tolist()))
    for b in range(0, len(t), 10):
        seg = slice(b, b + 10)
        for k in (b + int(np.argmax(x[seg])), b + int(np.argmin(x[seg]))):
            assert kept[t[k]] == x[k]
    assert len(minmax_decimate(t, x, 1)[0]) == len(minmax_decimate(t, x, 2)[0]) == len(t)  # nothing to drop


def _long_runs(seconds: float = 4.0) -> dict:
    """Three two-axis runs of ``seconds`` at 10 kHz, filled with noise (the least compressible signal)."""
    rng = np.random.default_rng(1)
    n = int(seconds / 1e-4)
    t = np.arange(n) * 1e-4
    col = lambda scale: rng.normal(scale=scale, size=(n, 2))  # noqa: E731
    return {name: Run(t=t, hand_unit=col(5e-4), moving_mass=col(5e-3), foup_acc=col(3.0),
                      control_current=col(1.0), disturbance_current=col(1.0), end_stop_hits=0,
                      saturation_fraction=0.0, axes="xy") for name in ("open_loop", "dobc", "dobc_thesis")}


def test_a_4_s_two_axis_recording_stays_under_5_mb_and_full_rate_is_there_when_asked(tmp_path):
    """Three runs x two axes x five signals of noise, 4 s: measured 2.9 MB decimated, 26.7 MB at full rate."""
    runs = _long_runs()
    small = write_recording(tmp_path / "r.rrd", runs, title="size")
    full = write_recording(tmp_path / "full.rrd", runs, title="size", full_rate=True)
    assert small.stat().st_size < 5e6
    assert full.stat().st_size > 6 * small.stat().st_size
