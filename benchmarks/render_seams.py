"""Render the seams of two mixes for docs/ (rest pose, junction in red): not a test.

    python benchmarks/render_seams.py    # writes docs/seam_centaur.png, docs/seam_tail.png
"""

import logging
import sys
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))

from bench_surface import ASSETS, MIXES  # noqa: E402
from skinmixer.plan import make_plan  # noqa: E402
from skinmixer.recipe import parse_recipe  # noqa: E402
from skinmixer.samples.sheet import SheetRenderer, face_colors  # noqa: E402
from skinmixer.surface import fuse  # noqa: E402

VIEWS = [(35, 10), (100, 5), (-140, 20)]


def render(name, out, tile=420):
    from PIL import Image, ImageDraw

    models, actions = MIXES[name]
    plan = make_plan(parse_recipe({"models": models, "actions": actions}, ASSETS, name))
    s = fuse(plan)
    cols = np.zeros((len(s.triangles), 3))
    for mi, m in enumerate(s.models):
        model = plan.models[m]
        sel = s.face_model == mi
        cols[sel] = face_colors(model)[s.face_source[sel]]
    cols[s.face_model < 0] = [0.85, 0.25, 0.2]
    # Frame the junction and its surroundings.
    jv = s.positions[np.unique(s.triangles[s.face_model < 0])]
    c, r = (jv.min(0) + jv.max(0)) / 2, np.ptp(jv, axis=0).max() * 1.2
    renderer = SheetRenderer(tile)
    tiles = [renderer.render(s.positions, s.triangles, cols, yaw=y, pitch=p, bounds=(c - r, c + r)) for y, p in VIEWS]
    img = Image.fromarray(np.hstack(tiles))
    st = s.stats
    ImageDraw.Draw(img).text((8, 6), f"{name}: {st['junction_faces']} junction faces (red), open seam edges "
                             f"{st['open_seam_edges']}, quad ratio {st['junction_quad_ratio']:.2f}", fill=(20, 20, 30))
    img.save(out, optimize=True)


if __name__ == "__main__":
    logging.disable(logging.WARNING)
    for name in ("centaur", "tail"):
        render(name, ROOT / "docs" / f"seam_{name}.png")
