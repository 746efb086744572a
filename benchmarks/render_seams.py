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
from skinmixer.pipeline import mix  # noqa: E402
from skinmixer_viewer import Renderer  # noqa: E402

VIEWS = [(35, 10), (100, 5), (-140, 20)]


def render(name, out, tile=420):
    """Three views of a mix's junction (red) framed on the junction and its surroundings."""
    from PIL import Image, ImageDraw

    from skinmixer.metrics import junction_faces

    models, actions = MIXES[name]
    models = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
    result = mix({"models": models, "actions": actions, "name": name})
    m = result.model
    jv = m.mesh.positions[np.unique(m.mesh.triangles[junction_faces(m)])]
    c, r = (jv.min(0) + jv.max(0)) / 2, np.ptp(jv, axis=0).max() * 1.2
    renderer = Renderer(m, (tile, tile))
    renderer.set_mode("junction")
    tiles = [renderer.render(None, 0.0, yaw=y, pitch=p, bounds=(c - r, c + r)) for y, p in VIEWS]
    img = Image.fromarray(np.hstack(tiles))
    st = result.report["mesh"]
    ImageDraw.Draw(img).text((8, 6), f"{name}: {st['junction_faces']} junction faces (red), open seam edges "
                             f"{st['open_seam_edges']}, quad ratio {st['junction_quad_ratio']:.2f}", fill=(20, 20, 30))
    img.save(out, optimize=True)


if __name__ == "__main__":
    logging.disable(logging.WARNING)
    for name in ("centaur", "tail"):
        render(name, ROOT / "docs" / f"seam_{name}.png")
