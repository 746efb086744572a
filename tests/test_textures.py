"""Base colours: sRGB decoding of textures (colour through the curve, alpha linear)."""

import io
from types import SimpleNamespace

import numpy as np

from skinmixer.textures import BaseColor, linear_to_srgb, srgb_to_linear


def test_texture_colour_is_decoded_from_srgb_and_alpha_is_not():
    from PIL import Image
    rgba = np.array([[[0, 128, 255, 128], [64, 32, 16, 0]]], dtype=np.uint8)
    buf = io.BytesIO()
    Image.fromarray(rgba, "RGBA").save(buf, format="PNG")
    model = SimpleNamespace(materials=SimpleNamespace(textures=[{"source": 0}], images=[SimpleNamespace(data=buf.getvalue())]))
    img = BaseColor(model)._image(0)
    assert img.shape == (1, 2, 4)
    assert np.allclose(img[..., :3], srgb_to_linear(rgba[..., :3] / 255.0), atol=1e-6)
    assert np.allclose(img[..., 3], rgba[..., 3] / 255.0)           # alpha is linear coverage
    assert np.allclose(linear_to_srgb(srgb_to_linear(np.linspace(0, 1, 11))), np.linspace(0, 1, 11))
