import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))
MODELS = ROOT / "models"
SCENE_FILES = {"hand_unit_x": MODELS / "scene_hand_unit_x.xml", "foup_x": MODELS / "scene_foup_x.xml",
               "foup_xy": MODELS / "scene_foup_xy.xml"}
