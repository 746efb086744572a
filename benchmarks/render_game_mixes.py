"""Render four of issue 14's game-character mixes for docs/ (not a test): the deer-taur, the
mermaid, the raptor-tailed platformer and the three-legged deer; per mix the rest pose with
the junction in red, shaded from two sides, and a frame of one of its completed clips.

    python benchmarks/render_game_mixes.py
"""

import logging
import os
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from real_mixes import GAME_MIXES  # noqa: E402
from skinmixer import mix  # noqa: E402
from skinmixer_viewer import Renderer  # noqa: E402

ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))
SIZE = (300, 300)
# (mix, clip shown: a completed clip of the output, by prefix, and its time)
SHOWN = [("deer_taur", "deer.AnimalArmature|Walk", 0.4), ("mermaid", "fish.Armature|Swim", 0.5),
         ("raptor_tail", "hum.CharacterArmature|Run", 0.3), ("three_legs", "deer.AnimalArmature|Gallop", 0.2)]


def sheet(model, clip: str, t: float, out: Path):
    from PIL import Image, ImageDraw
    r = Renderer(model, SIZE)
    tiles = []
    for label, c, mode, yaw in (("rest junction", None, "junction", 35.0), ("rest", None, "shaded", 35.0),
                                ("rest", None, "shaded", 215.0), (f"{clip} t={t:.2f}", clip, "shaded", 35.0)):
        r.set_mode(mode)
        img = Image.fromarray(r.render(c, t, "lbs", yaw=yaw))
        ImageDraw.Draw(img).text((6, 4), label, fill=(20, 20, 30))
        tiles.append(np.asarray(img))
    Image.fromarray(np.hstack(tiles)).save(out, optimize=True)


if __name__ == "__main__":
    logging.disable(logging.WARNING)
    for name, clip, t in SHOWN:
        models, actions = GAME_MIXES[name]
        models = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
        m = mix({"models": models, "actions": actions, "name": name, "animations": [clip.replace(".", ":", 1)]}).model
        sheet(m, m.clips[0].name, t, ROOT / "docs" / f"game_{name}.png")
        print("wrote", f"docs/game_{name}.png")
