import atexit
import os
import shutil
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
MODELS = ROOT / "models"
SCENE_FILES = {"hand_unit_x": MODELS / "scene_hand_unit_x.xml", "foup_x": MODELS / "scene_foup_x.xml",
               "foup_xy": MODELS / "scene_foup_xy.xml"}

# the suite learns its disturbances into a cache of its own (twin.disturbance_cache), not the user's; the
# scenarios it starts as subprocesses inherit it
_CACHE = tempfile.mkdtemp(prefix="oht-twin-test-cache-")
os.environ["OHT_TWIN_CACHE"] = _CACHE
atexit.register(shutil.rmtree, _CACHE, True)
