"""Base colours of a model's surface points, from its materials, textures and vertex colours.

glTF's base colour is baseColorFactor x baseColorTexture(uv) x COLOR_0; textures are sRGB,
factors and vertex colours linear. Used to bake the junction's vertex colours (paper
section 7.2) and by the viewer.
"""

from __future__ import annotations

import io

import numpy as np

from .model import Model


def srgb_to_linear(c: np.ndarray) -> np.ndarray:
    return np.where(c <= 0.04045, c / 12.92, ((c + 0.055) / 1.055) ** 2.4)


def linear_to_srgb(c: np.ndarray) -> np.ndarray:
    c = np.clip(c, 0, 1)
    return np.where(c <= 0.0031308, c * 12.92, 1.055 * c ** (1 / 2.4) - 0.055)


class BaseColor:
    """Evaluates a model's linear RGBA base colour at points given by (face, barycentrics)."""

    def __init__(self, model: Model):
        self.model = model
        self._images: dict[int, np.ndarray | None] = {}

    def image_bytes(self, material: int):
        """(PIL RGBA image, UV set) of a material's base colour texture, or None."""
        mats = self.model.materials.materials
        if not 0 <= material < len(mats):
            return None
        info = mats[material].get("pbrMetallicRoughness", {}).get("baseColorTexture")
        if info is None:
            return None
        try:
            from PIL import Image
            tex = self.model.materials.textures[info["index"]]
            img = Image.open(io.BytesIO(self.model.materials.images[tex["source"]].data)).convert("RGBA")
        except Exception:
            return None
        return img, int(info.get("texCoord", 0))

    def _image(self, tex_index: int):
        if tex_index in self._images:
            return self._images[tex_index]
        img = None
        try:
            from PIL import Image
            tex = self.model.materials.textures[tex_index]
            data = self.model.materials.images[tex["source"]].data
            with Image.open(io.BytesIO(data)) as im:
                rgba = np.asarray(im.convert("RGBA"))
                # Colour through the sRGB curve by a 256-entry table; alpha is linear.
                lut = srgb_to_linear(np.arange(256) / 255.0).astype(np.float32)
                img = np.concatenate([lut[rgba[..., :3]], (rgba[..., 3:] / np.float32(255.0))], axis=-1)
        except Exception:     # an undecodable or missing image: the factor alone
            img = None
        self._images[tex_index] = img
        return img

    def at(self, faces: np.ndarray, bary: np.ndarray, texture: bool = True) -> np.ndarray:
        """(n, 4) linear RGBA at points on ``faces`` (n,) with barycentrics (n, 3); without
        ``texture``, only factor x vertex colour (a renderer samples the texture itself)."""
        mesh = self.model.mesh
        mats = self.model.materials.materials
        out = np.ones((len(faces), 4))
        tri = mesh.triangles[faces]
        fm = mesh.face_material[faces]
        for m in np.unique(fm):
            sel = fm == m
            pbr = mats[m].get("pbrMetallicRoughness", {}) if 0 <= m < len(mats) else {}
            out[sel] *= np.asarray(pbr.get("baseColorFactor", [1, 1, 1, 1]), dtype=np.float64)
            info = pbr.get("baseColorTexture")
            if info is None or not texture:
                continue
            uv_set = info.get("texCoord", 0)
            img = self._image(info["index"])
            if img is None or uv_set >= len(mesh.uvs):
                continue
            uv = np.einsum("nk,nkc->nc", bary[sel], mesh.uvs[uv_set][tri[sel]])
            out[sel] *= bilinear(img, uv)
        if mesh.colors:
            out *= np.einsum("nk,nkc->nc", bary, mesh.colors[0][tri])
        return out


def bilinear(img: np.ndarray, uv: np.ndarray) -> np.ndarray:
    """Sample (H, W, C) at glTF UVs (n, 2) (origin top left, repeat wrapping), bilinear."""
    h, w = img.shape[:2]
    x = (uv[:, 0] % 1.0) * w - 0.5
    y = (uv[:, 1] % 1.0) * h - 0.5
    x0, y0 = np.floor(x).astype(int), np.floor(y).astype(int)
    fx, fy = (x - x0)[:, None], (y - y0)[:, None]
    def px(xx, yy):
        return img[yy % h, xx % w]
    return ((1 - fx) * (1 - fy) * px(x0, y0) + fx * (1 - fy) * px(x0 + 1, y0)
            + (1 - fx) * fy * px(x0, y0 + 1) + fx * fy * px(x0 + 1, y0 + 1))
