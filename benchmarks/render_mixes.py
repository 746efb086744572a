"""Render three mixed results for docs/ (not a test): the sample centaur, a fox tail on
cesium_man, a cesium arm on mannequiny; rest pose (junction in red) and clip frames.

    python benchmarks/render_mixes.py
"""

import logging
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench_surface import ASSETS, MIXES  # noqa: E402
from skinmixer import mix  # noqa: E402
from skinmixer_viewer import Renderer  # noqa: E402

SIZE = (300, 300)


def sheet(model, shots, out):
    from PIL import Image, ImageDraw
    r = Renderer(model, SIZE)
    tiles = []
    for clip, t, kind, mode in shots:
        r.set_mode(mode)
        img = Image.fromarray(r.render(clip, t, kind))
        ImageDraw.Draw(img).text((6, 4), f"{clip or 'rest'} {'' if clip is None else f't={t:.2f}'} {kind}"
                                          f"{' junction' if mode == 'junction' else ''}", fill=(20, 20, 30))
        tiles.append(np.asarray(img))
    Image.fromarray(np.hstack(tiles)).save(out, optimize=True)


if __name__ == "__main__":
    logging.disable(logging.WARNING)
    centaur = mix(ROOT / "sample_assets" / "centaur.mix.json").model
    sheet(centaur, [(None, 0, "lbs", "junction"), ("horse.walk", 0.3, "lbs", "shaded"),
                    ("human.wave", 1.2, "dqs", "shaded"), ("horse.gallop", 0.2, "dqs", "shaded")],
          ROOT / "docs" / "mix_centaur.png")
    for name, shots in (("tail", [(None, 0, "lbs", "junction"), ("man.clip0", 0.5, "lbs", "shaded"),
                                  ("fox.Survey", 1.5, "dqs", "shaded"), ("fox.Run", 0.4, "lbs", "shaded")]),
                        ("arm_swap", [(None, 0, "lbs", "junction"), ("human.run_root.001", 0.3, "lbs", "shaded"),
                                      ("man.clip0", 0.8, "dqs", "shaded"), ("human.fight_punch_root.001", 0.25, "lbs",
                                                                           "shaded")])):
        models, actions = MIXES[name]
        models = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
        m = mix({"models": models, "actions": actions, "name": name}).model
        sheet(m, shots, ROOT / "docs" / f"mix_{name}.png")
