import argparse
import atexit
import importlib.util
import json
import os
import shutil
import sys
import tempfile
import warnings
from pathlib import Path

# before numpy loads: the pytest-xdist workers share the machine's cores, so BLAS threads of their own only
# contend for them (beside a MuJoCo batch on the other worker, a lstsq-bound sweep test ran 5x slower)
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import pytest  # noqa: E402

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
MODELS = ROOT / "models"
SCENE_FILES = {"hand_unit_x": MODELS / "scene_hand_unit_x.xml", "foup_x": MODELS / "scene_foup_x.xml",
               "foup_xy": MODELS / "scene_foup_xy.xml"}

# the suite learns its disturbances into a cache of its own (twin.disturbance_cache), not the user's; the
# commands it runs, in process or as subprocesses, use it too. The workers of one pytest-xdist run share it (the cache
# writes atomically and checks every entry's key on reading), so a reference one worker learnt is not learnt
# again by the other; the last worker to exit removes it
_RUN = os.environ.get("PYTEST_XDIST_TESTRUNUID")
if _RUN:
    _CACHE = os.path.join(tempfile.gettempdir(), f"oht-twin-test-cache-{_RUN}")
    os.makedirs(_CACHE, exist_ok=True)
else:
    _CACHE = tempfile.mkdtemp(prefix="oht-twin-test-cache-")
os.environ["OHT_TWIN_CACHE"] = _CACHE
atexit.register(shutil.rmtree, _CACHE, True)


class Ran:
    """What ``oht-twin ARGS`` returned and printed (the fields of ``subprocess.CompletedProcess`` it shares)."""

    def __init__(self, returncode: int, stdout: str, stderr: str):
        self.returncode, self.stdout, self.stderr = returncode, stdout, stderr


def run_cli(capfd, *argv) -> Ran:
    """``oht-twin ARGV`` in this process: :func:`twin.cli.main` as the console script calls it, with what it
    wrote to stdout and stderr as a process would have: ``capfd`` (pytest's fixture) takes the file
    descriptors, so output from C code counts, and Python warnings are printed to stderr as an interpreter
    prints them, not kept aside by pytest. No interpreter start-up and imports (~2.5 s) per call; the console
    script and ``python -m twin.cli`` themselves are tested by subprocess elsewhere."""
    from twin import cli

    capfd.readouterr()
    with warnings.catch_warnings(record=True) as caught:
        warnings.simplefilter("default")
        try:
            code = cli.main([str(a) for a in argv])
        except SystemExit as exc:  # argparse's own exits, as the interpreter turns them into a status
            if exc.code is None or isinstance(exc.code, int):
                code = exc.code or 0
            else:
                print(exc.code, file=sys.stderr)
                code = 1
        for w in caught:
            sys.stderr.write(warnings.formatwarning(w.message, w.category, w.filename, w.lineno))
    out = capfd.readouterr()
    return Ran(code, out.out, out.err)


def _keys(obj) -> set:
    """Every key of ``obj``, nested dicts and lists included."""
    if isinstance(obj, dict):
        return set(map(str, obj)).union(*(_keys(v) for v in obj.values()))
    if isinstance(obj, list):
        return set().union(*(_keys(v) for v in obj))
    return set()


def read_result(path) -> dict:
    """A result file (``results.json``, ``compare.json``, ``fit.json``, ``ilc.json``) as a dict, after checking that
    it names its units once: a ``units`` block first, for every key that holds a number, and no number under a
    key whose unit a reader would have to guess."""
    from twin.result_units import units_block, unnamed

    res = json.loads(Path(path).read_text())
    assert next(iter(res)) == "units", f"{path}: no units block first"
    body = {k: v for k, v in res.items() if k != "units"}
    assert res["units"] == units_block(body), f"{path}: the units block is not the one its keys give"
    assert set(res["units"]) <= _keys(body), f"{path}: the units block names keys the file does not hold"
    assert not unnamed(body), f"{path}: numbers under keys that name no unit: {unnamed(body)}"
    return res


def scenario_parser(name: str) -> argparse.ArgumentParser:
    """The parser ``scenarios/NAME.py`` builds, caught as its ``main`` calls ``parse_args`` (so nothing runs)."""
    spec = importlib.util.spec_from_file_location(f"parser_of_{name}", ROOT / "scenarios" / f"{name}.py")
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    caught = {}

    def grab(self, args=None, namespace=None):
        caught["parser"] = self
        raise SystemExit(0)

    with pytest.MonkeyPatch.context() as mp:
        mp.setattr(argparse.ArgumentParser, "parse_args", grab)
        try:
            module.main([])
        except SystemExit:
            pass
    return caught["parser"]
