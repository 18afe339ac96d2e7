"""Rerun recordings: the contract's entity tree, open and closed loop overlaid, a file `rerun rrd verify` accepts."""
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import ROOT
from controllers.dobc import DoublePI
from twin.closed_loop import run
from twin.recording import write_recording
from twin.scenes import load_model


def test_recording_of_open_and_closed_loop_verifies(tmp_path):
    t = np.arange(3000) * 1e-4
    dist = np.column_stack([0.5 * np.sin(2 * np.pi * 6 * t), 0.3 * np.sin(2 * np.pi * 8 * t)])
    model = load_model("foup_xy", friction=True)
    runs = {"open_loop": run(model, dist, None, axes="xy", pose_every=100),
            "pid": run(model, dist, DoublePI(1e-4, 2), axes="xy", pose_every=100)}
    path = write_recording(tmp_path / "recording.rrd", runs, title="test", model=model,
                           poses=runs["pid"].extra["poses"])
    assert path.stat().st_size > 10000 and not list(tmp_path.glob(".*.tmp"))
    rerun = shutil.which("rerun")
    if rerun is None:
        pytest.skip("rerun CLI not on PATH")
    verify = subprocess.run([rerun, "rrd", "verify", str(path)], capture_output=True, text=True)
    assert verify.returncode == 0, verify.stderr
    listing = subprocess.run([rerun, "rrd", "stats", str(path)], capture_output=True, text=True)
    assert listing.returncode == 0
    for entity in ("/hand_unit/x/open_loop", "/hand_unit/y/pid", "/foup/acc/x/pid", "/control_vca/y/stroke/pid",
                   "/control_vca/x/stroke/limit_hi", "/control_vca/x/current/pid", "/disturbance/y/open_loop",
                   "/world/hand_unit", "/world/tendons"):
        assert entity + ":" in listing.stdout, entity


def test_view_refuses_what_is_not_a_recording(tmp_path):
    r = subprocess.run([sys.executable, "-m", "twin.cli", "view", str(tmp_path / "missing.rrd")], cwd=ROOT,
                       capture_output=True, text=True)
    assert r.returncode == 2 and "not an .rrd" in r.stderr
