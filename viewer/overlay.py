"""The window's text overlay (issue 21): lines drawn onto the frame with Pillow, which the
project already uses; no GUI toolkit."""

from __future__ import annotations

import functools

import numpy as np

WHITE, RED, ORANGE, GREEN = (235, 238, 242), (255, 110, 100), (255, 190, 90), (140, 230, 150)


@functools.lru_cache(maxsize=1)
def _font():
    from PIL import ImageFont
    try:
        return ImageFont.load_default(size=14)
    except TypeError:                  # Pillow < 10.1: the small bitmap font
        return ImageFont.load_default()


def draw_lines(img: np.ndarray, lines: list[tuple[str, tuple]], corner: str = "top") -> np.ndarray:
    """``img`` (H, W, 3) uint8 with ``lines`` [(text, rgb)] on a translucent dark panel at the
    top-left (``corner`` "top") or bottom-left ("bottom"); a new array."""
    from PIL import Image, ImageDraw
    lines = [(t, c) for t, c in lines if t]
    if not lines:
        return img
    base = Image.fromarray(img).convert("RGBA")
    layer = Image.new("RGBA", base.size, (0, 0, 0, 0))
    draw = ImageDraw.Draw(layer)
    font = _font()
    step = 18
    width = max(draw.textlength(t, font=font) for t, _ in lines) + 16
    height = step * len(lines) + 10
    y0 = 0 if corner == "top" else base.size[1] - height
    draw.rectangle([0, y0, min(width, base.size[0]), y0 + height], fill=(20, 22, 28, 170))
    for k, (text, colour) in enumerate(lines):
        draw.text((8, y0 + 5 + k * step), text, font=font, fill=(*colour, 255))
    return np.asarray(Image.alpha_composite(base, layer).convert("RGB"))
