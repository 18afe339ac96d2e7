"""Non-physical scene values are refused with one line naming the file and the value."""
import re
import shutil
import subprocess
import sys

import numpy as np
import pytest

from conftest import MODELS, ROOT
from sysid.plant import InputError
from twin.closed_loop import run
from twin.errors import ControllerFailure, DivergenceError, SceneError
from twin.harness import parse_seeds
from twin.scenes import load_model


def _broken_scene(tmp_path, old, new, part=None):
    """Copy models/ and replace ``old`` by ``new`` in the scene file (or in ``part``)."""
    dst = tmp_path / "models"
    shutil.copytree(MODELS, dst)
    target = dst / (part or "scene_foup_x.xml")
    text = target.read_text()
    assert old in text
    target.write_text(text.replace(old, new, 1))
    return dst / "scene_foup_x.xml"


@pytest.mark.parametrize("old,new,needle", [
    ('mass="4.0"', 'mass="-4.0"', "foup"),
    ('mass="4.0"', 'mass="0"', "foup"),
    ('<default class="clamp_x"><joint stiffness="', '<default class="clamp_x"><joint stiffness="-', "foup_clamp_x"),
    ('<default class="actuation_vca_x"><joint stiffness="', '<default class="actuation_vca_x"><joint stiffness="-',
     "disturbance_vca_x"),
])
def test_non_physical_value_refused(tmp_path, old, new, needle):
    part = "foup_body.xml" if "mass" in old else None
    path = _broken_scene(tmp_path, old, new, part)
    with pytest.raises(SceneError) as err:
        load_model(path)
    msg = str(err.value)
    assert "\n" not in msg and str(path) in msg and needle in msg


def test_negative_damping_refused(tmp_path):
    text = (MODELS / "scene_foup_x.xml").read_text()
    line = next(ln for ln in text.splitlines() if 'class="frame_x"' in ln)
    path = _broken_scene(tmp_path, line, re.sub(r'damping="[^"]*"', 'damping="-3"', line))
    with pytest.raises(SceneError, match="frame_x"):
        load_model(path)


def test_zero_stroke_refused(tmp_path):
    path = _broken_scene(tmp_path, 'range="-0.0112 0.0112"', 'range="0 0"', "common.xml")
    with pytest.raises(SceneError, match="moving_mass_x.*stroke"):
        load_model(path)


def test_unknown_scene_and_missing_file():
    with pytest.raises(SceneError, match="unknown scene"):
        load_model("foup_zz")
    with pytest.raises(SceneError, match="not found"):
        load_model("/nonexistent/scene.xml")


def test_cli_bad_scene_exit_2(tmp_path):
    """Through the console entry (``python -m twin.cli``), as a user types it."""
    r = subprocess.run([sys.executable, "-m", "twin.cli", "compare", "nope", "--out", str(tmp_path / "o")],
                       capture_output=True, text=True, cwd=ROOT)
    assert r.returncode == 2
    assert len(r.stderr.strip().splitlines()) == 1 and "nope" in r.stderr
    assert not (tmp_path / "o").exists()


def test_seed_lists_take_ranges_and_refuse_bad_text_with_the_option_named():
    assert parse_seeds("0,5,7") == [0, 5, 7]
    assert parse_seeds("10-13, 40,11") == [10, 11, 12, 13, 40]
    for bad in ("", "a", "5-2", "-3", "1-", "1,,2", "1-2-3", "1.5"):
        with pytest.raises(InputError, match="--test-seeds"):
            parse_seeds(bad, "--test-seeds")
    # a range's typo is refused at once, not planned in memory (a walkthrough's 0-100000000 took 4 GB in 8 s)
    for huge in ("0-100000000", "0-10000", "0-6000,10000-16000"):
        with pytest.raises(InputError, match=r"seeds, more than 10000 \(each one run or more\)"):
            parse_seeds(huge)
    assert len(parse_seeds("0-9999")) == len(parse_seeds("0-9999,0,5-20")) == 10000  # the union is counted


class _Returns:
    """A controller of one's own whose steps return zero current until sample ``at``, then ``value`` (a mistake a
    user can make)."""

    def __init__(self, value, at=0):
        self.value, self.at, self.k = value, at, 0

    def reset(self, batch):
        self.k = 0

    def step(self, x_hu, x_mm):
        self.k += 1
        return self.value if self.k > self.at else np.zeros_like(x_hu)


@pytest.mark.parametrize("value, needle", [
    (0.1, r"returned float of shape \(\); the loop needs the current \[A\] as an array of shape \(batch=1, axes=2\)"),
    (np.zeros(3), r"returned ndarray of shape \(3,\)"),
    (np.zeros((1, 3)), r"shape \(1, 3\)"),
])
def test_a_controller_output_of_the_wrong_shape_is_refused_at_its_first_step(value, needle):
    dist = np.zeros((20, 2))
    with pytest.raises(ValueError, match=needle):
        run("foup_xy", dist, _Returns(value), axes="xy")


def test_a_controller_that_returns_nan_is_named_at_the_sample_it_did():
    """Not the MuJoCo warning the NaN would raise one step later: the controller's output, and when (sample 7,
    after seven good ones)."""
    dist = np.zeros((20, 1))
    with pytest.raises(DivergenceError, match=r"controller.step returned a non-finite current \[nan\] A at t = "
                                              r"0.0007 s") as exc:
        run("foup_x", dist, _Returns(np.full((1, 1), np.nan), at=7), axes="x")
    assert exc.value.sample == 7


def test_a_controller_that_turns_to_complex_currents_midway_is_stopped_there():
    """Real at the first sample, complex from sample 7: the run stops there, naming what it returned (np.isfinite
    passes a complex number, which MuJoCo's ctrl could not take)."""
    with pytest.raises(ControllerFailure, match=r"controller.step returned complex128 values at t = 0.0007 s") as exc:
        run("foup_x", np.zeros((20, 1)), _Returns(np.full((1, 1), 0.1 + 1j), at=7), axes="x")
    assert exc.value.sample == 7


@pytest.mark.parametrize("scene, axes", [("foup_xy", "z"), ("foup_xy", "yx"), ("foup_x", "xy"), ("foup_x", "y"),
                                         ("foup_xy", ["x"])])
def test_axes_the_scene_does_not_drive_or_in_another_order_are_refused(scene, axes):
    with pytest.raises(ValueError, match=r"axes .* must be 'x', 'y' or 'xy' \(in that order\), of the axes this "
                                         r"scene drives"):
        run(scene, np.zeros((10, len(axes))), None, axes=axes)
