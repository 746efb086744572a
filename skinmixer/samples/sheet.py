"""A contact sheet of models: the rest pose, then one frame of each clip (docs/samples.png).

Rendered with the viewer (GPU skinning, headless EGL); needs the ``viewer`` extra.
"""

from __future__ import annotations

from ..model import Model
from ..skinning import lbs


def contact_sheet(models: list[Model], path, tile: int = 220, per_row: int = 4) -> None:
    """Write a PNG: one row per model, its rest pose then the frame at 37 % of each clip."""
    from PIL import Image, ImageDraw

    from skinmixer_viewer import Renderer
    from skinmixer_viewer.context import headless

    ctx = headless()
    rows = []
    for m in models:
        r = Renderer(m, (tile, tile), ctx=ctx)
        shots = [("rest", None, 0.0)] + [(c.name, c, c.start + 0.37 * c.duration) for c in m.clips]
        shots = shots[:per_row]
        # One camera per row: the union of the shots, each recentred (root motion walks away).
        boxes = []
        for _, c, t in shots:
            p = lbs(m.mesh.positions, m.skin, r.matrices(c, t)[0])
            boxes.append((p.min(0), p.max(0)))
        size = max(float((hi - lo).max()) for lo, hi in boxes) / 2
        tiles = []
        for (name, c, t), (lo, hi) in zip(shots, boxes):
            centre = (lo + hi) / 2
            img = Image.fromarray(r.render(c, t, bounds=(centre - size, centre + size)))
            ImageDraw.Draw(img).text((6, 4), f"{m.name}: {name}", fill=(20, 20, 30))
            tiles.append(img)
        rows.append(tiles)
    sheet = Image.new("RGB", (tile * per_row, tile * len(rows)), (255, 255, 255))
    for i, tiles in enumerate(rows):
        for k, img in enumerate(tiles):
            sheet.paste(img, (k * tile, i * tile))
    sheet.save(path, optimize=True)
