"""twin.kernels: one compiled kernel pair serves every run (any controller, gains, sensor, axes), bit for bit.

The kernels are compiled once per process (and cached on disk) with everything that differs between runs
passed as arguments; a run must not see anything of the run before it. Each compiled run is checked
sample for sample against the Python loop (``compiled=False``, the numpy controllers of controllers.dobc),
and the whole sequence once more in reverse order.
"""
import os
import subprocess
import sys

import control
import numpy as np
import pytest

from conftest import ROOT
from controllers.dobc import DOBC, DoublePI, PIGains
from controllers.lumped_model import transfer_function_311
from controllers.observer import discretize, observer_tf
from twin.parameters import lumped_parameters
from twin.scenes import home_qpos, load_model
from twin.sensors import PositionSensor

DT = 1e-4
N = 1500  # samples per run (0.15 s)
FIELDS = ("hand_unit", "moving_mass", "control_current", "foup_acc", "clamp_travel")


def _runs():
    """Name -> (scene, disturbance, controller maker, run keywords): DOBC, double PI, open loop, sensors."""
    xy = load_model("foup_xy", friction=True)
    hx = load_model("hand_unit_x", friction=True)
    p = lumped_parameters(xy, "x", home_qpos(xy))
    s = control.tf("s")
    do = discretize(observer_tf(transfer_function_311(p), 80.0), DT, "tustin")
    q = discretize((80.0 / (s + 80.0)) ** 2, DT, "tustin")
    t = np.arange(N) * DT
    d2 = np.column_stack([0.5 * np.sin(2 * np.pi * 6 * t), 0.4 * np.sin(2 * np.pi * 9 * t)])
    qpd = PositionSensor.quadrant_photodiode(30e-9, 2000.0, order=2, seed=3)
    return {
        "dobc_q_photodiode": (xy, d2, lambda: DOBC(DT, do.sos, 2, q_sos=q.sos), dict(axes="xy", sensor=qpd)),
        "double_pi_other_gains": (xy, d2, lambda: DoublePI(DT, 2, PIGains(3000.0, 10000.0, 300.0, 0.0, 5.0)),
                                  dict(axes="xy")),
        "open_loop_encoder": (xy, d2, lambda: None, dict(axes="xy", sensor=PositionSensor.encoder(2.5e-6))),
        "dobc_one_axis_unquantized": (hx, 1.3 * d2[:, :1], lambda: DOBC(DT, do.sos, 1), dict(axes="x",
                                                                                             quantize=False)),
    }


def _signals(r):
    return [getattr(r, f) for f in FIELDS] + [r.extra["measured_hand_unit"], r.end_stop_hits, r.saturation_fraction]


def _assert_same(a, b, name):
    for f, x, y in zip(FIELDS + ("measured_hand_unit", "end_stop_hits", "saturation_fraction"), a, b):
        if x is None or y is None:
            assert x is None and y is None, (name, f)
        else:
            np.testing.assert_array_equal(x, y, err_msg=f"{name}: {f}")


def test_runs_in_a_row_with_different_controllers_equal_the_python_loop_in_either_order():
    from twin import kernels
    from twin.closed_loop import run

    cases = _runs()
    first = {}
    for name, (model, dist, make, kw) in cases.items():
        first[name] = _signals(run(model, dist, make(), **kw))
        _assert_same(first[name], _signals(run(model, dist, make(), compiled=False, **kw)), name)
    for name, (model, dist, make, kw) in reversed(cases.items()):
        _assert_same(first[name], _signals(run(model, dist, make(), **kw)), name + " (reverse order)")
    # the open loop ran without a control current and the controllers with one: the runs differ
    assert not np.any(first["open_loop_encoder"][2]) and np.all(np.any(first["double_pi_other_gains"][2], axis=0))
    # one compiled specialization serves all of them (no recompilation per controller, sensor or axis count)
    assert len(kernels.before.signatures) == 1 and len(kernels.after.signatures) == 1


_NO_CACHE_RUN = """
import numpy as np, numba.core.caching as c
def refuse(self):
    raise OSError("read-only")
c._CacheLocator.ensure_cache_path = refuse  # every cache directory unwritable
from twin import kernels
from controllers.dobc import DoublePI
from twin.closed_loop import run
from twin.scenes import load_model
assert type(kernels.before._cache).__name__ == "NullCache", kernels.before._cache
t = np.arange(300) * 1e-4
r = run(load_model("hand_unit_x"), 0.5 * np.sin(2 * np.pi * 6 * t)[:, None], DoublePI(1e-4))
np.save(__import__("sys").argv[1], np.column_stack([r.hand_unit, r.moving_mass, r.control_current]))
"""


@pytest.mark.slow
def test_kernels_compile_in_memory_when_no_cache_directory_is_writable(tmp_path):
    """A read-only checkout (and home) must not break the import: numba's cache is skipped, results unchanged."""
    from twin.closed_loop import run

    out = tmp_path / "r.npy"
    env = {**os.environ, "PYTHONPATH": str(ROOT)}
    env.pop("NUMBA_CACHE_DIR", None)
    proc = subprocess.run([sys.executable, "-c", _NO_CACHE_RUN, str(out)], cwd=ROOT, env=env, capture_output=True,
                          text=True, timeout=300)
    assert proc.returncode == 0, proc.stderr[-2000:]
    t = np.arange(300) * 1e-4
    r = run(load_model("hand_unit_x"), 0.5 * np.sin(2 * np.pi * 6 * t)[:, None], DoublePI(1e-4))
    np.testing.assert_array_equal(np.load(out), np.column_stack([r.hand_unit, r.moving_mass, r.control_current]))



def test_a_first_compile_is_announced_once_and_a_cached_kernel_is_not(tmp_path, capsys):
    """A kernel that has neither been compiled in this process nor cached on disk gets a status line before and
    one with its time after; once compiled (and once cached: a fresh import of the same file) it gets none."""
    import importlib.util

    from twin.jit import compile_status, needs_compiling

    (tmp_path / "fresh_kernel.py").write_text("from twin.jit import kernel\n\n\n@kernel\ndef add_one(x):\n"
                                              "    return x + 1.0\n")

    def load():
        spec = importlib.util.spec_from_file_location("fresh_kernel", tmp_path / "fresh_kernel.py")
        module = importlib.util.module_from_spec(spec)
        spec.loader.exec_module(module)
        return module.add_one

    f = load()
    assert needs_compiling(f)
    with compile_status("test kernel", f):
        assert f(1.0) == 2.0
    err = capsys.readouterr().err.splitlines()
    assert err[0] == "test kernel: compiling (once per installation) ..." and err[1].startswith("test kernel: compiled in")
    assert not needs_compiling(f) and not needs_compiling(load())  # compiled here; cached on disk
    with compile_status("test kernel", load()):
        pass
    assert capsys.readouterr().err == ""
