"""oht-twin list and compare end to end."""
import json
import subprocess
import sys

from conftest import ROOT


def _cli(*args):
    return subprocess.run([sys.executable, "-m", "twin.cli", *args], capture_output=True, text=True, cwd=ROOT)


def test_list():
    r = _cli("list")
    assert r.returncode == 0
    assert "twin_vs_lumped" in r.stdout


def test_compare_writes_json_and_bode(tmp_path):
    r = _cli("compare", "hand_unit_x", "--out", str(tmp_path))
    assert r.returncode == 0, r.stderr
    report = json.loads((tmp_path / "compare.json").read_text())
    assert (tmp_path / "bode.png").stat().st_size > 10000
    assert report["thesis_eq"] == "3.8"
    curves = report["curves"]
    # 3.8: peaks 4 and 10.8 Hz (printed; the curve's own maxima are 3.92 and 10.18), dip 4.2 Hz
    assert len(curves["thesis"]["resonances_hz"]) == 2 and len(curves["thesis"]["antiresonances_hz"]) == 1
    assert curves["twin"]["rms_db_vs_thesis"] <= 1.5
    assert curves["twin"]["rms_db_vs_lumped"] < 0.5
    td = report["time_domain"]
    assert td["small_amplitude"]["nrmse"] < 0.05  # linear regime: twin and lumped model agree
    assert set(td) == {"small_amplitude", "large_amplitude", "large_amplitude_friction"}
