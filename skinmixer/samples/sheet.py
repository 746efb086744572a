"""A contact sheet of posed models, rendered offscreen (moderngl on EGL, no display needed).

A small flat-shaded renderer for documentation images; the viewer package is the full one.
Needs the ``viewer`` extra (moderngl, pillow).
"""

from __future__ import annotations

import numpy as np

from ..model import Model
from ..skinning import pose

VERT = """
#version 330
uniform mat4 u_mvp;
uniform mat3 u_rot;
in vec3 in_pos; in vec3 in_nrm; in vec3 in_col;
out vec3 v_nrm; out vec3 v_col;
void main() { gl_Position = u_mvp * vec4(in_pos, 1.0); v_nrm = u_rot * in_nrm; v_col = in_col; }
"""
FRAG = """
#version 330
in vec3 v_nrm; in vec3 v_col;
out vec4 f_col;
void main() {
    vec3 n = normalize(v_nrm);
    float key = max(dot(n, normalize(vec3(0.4, 0.7, 0.6))), 0.0);
    float fill = max(dot(n, normalize(vec3(-0.6, 0.2, 0.3))), 0.0);
    f_col = vec4(v_col * (0.28 + 0.62 * key + 0.22 * fill), 1.0);
}
"""


def _view_rotation(yaw_deg: float, pitch_deg: float) -> np.ndarray:
    y, p = np.radians(yaw_deg), np.radians(pitch_deg)
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rx = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    return rx @ ry


def face_colors(model: Model) -> np.ndarray:
    """(F, 3) base colour of each face from its material."""
    cols = []
    for m in model.materials.materials:
        cols.append(m.get("pbrMetallicRoughness", {}).get("baseColorFactor", [0.8, 0.8, 0.8, 1])[:3])
    cols.append([0.8, 0.8, 0.8])
    return np.array(cols)[model.mesh.face_material]


class SheetRenderer:
    """Renders (positions, triangles, face colours) tiles into one image."""

    def __init__(self, tile: int = 256, supersample: int = 2):
        import moderngl

        self.ctx = moderngl.create_standalone_context(require=330, backend="egl")
        self.tile, self.ss = tile, supersample
        s = tile * supersample
        self.fbo = self.ctx.framebuffer(self.ctx.renderbuffer((s, s)), self.ctx.depth_renderbuffer((s, s)))
        self.prog = self.ctx.program(vertex_shader=VERT, fragment_shader=FRAG)

    def render(self, V: np.ndarray, F: np.ndarray, colors: np.ndarray, yaw: float = 35, pitch: float = 12,
               bounds: np.ndarray | None = None) -> np.ndarray:
        """(tile, tile, 3) uint8 image of the mesh, fitted to ``bounds`` (2, 3) or its own bbox."""
        from PIL import Image

        rot = _view_rotation(yaw, pitch)
        lo, hi = (V.min(0), V.max(0)) if bounds is None else bounds
        centre = (lo + hi) / 2
        corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
        extent = np.abs((corners - centre) @ rot.T).max() * 1.08
        mvp = np.eye(4)
        mvp[:3, :3] = rot / extent
        mvp[:3, 3] = -(rot @ centre) / extent
        mvp[2] *= -0.5          # depth: nearer (larger z after rotation) is smaller
        tri = V[F]
        n = np.cross(tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0])
        n /= np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-20)
        data = np.concatenate([tri.reshape(-1, 3), np.repeat(n, 3, axis=0), np.repeat(colors, 3, axis=0)], axis=1)
        vbo = self.ctx.buffer(data.astype("f4").tobytes())
        vao = self.ctx.vertex_array(self.prog, [(vbo, "3f 3f 3f", "in_pos", "in_nrm", "in_col")])
        self.prog["u_mvp"].write(mvp.T.astype("f4").tobytes())
        self.prog["u_rot"].write(rot.T.astype("f4").tobytes())
        self.fbo.use()
        self.ctx.enable(self.ctx.DEPTH_TEST)
        self.fbo.clear(0.93, 0.94, 0.96, 1.0, depth=1.0)
        vao.render()
        s = self.tile * self.ss
        img = np.frombuffer(self.fbo.read(components=3), dtype=np.uint8).reshape(s, s, 3)[::-1]
        vao.release()
        vbo.release()
        return np.asarray(Image.fromarray(img).resize((self.tile, self.tile), Image.LANCZOS))


def contact_sheet(models: list[Model], path, tile: int = 220, per_row: int = 4) -> None:
    """Write a PNG: one row per model, its rest pose then the middle frame of each clip."""
    from PIL import Image, ImageDraw

    r = SheetRenderer(tile)
    rows = []
    for m in models:
        cols = [face_colors(m)]
        shots = [("rest", pose(m))] + [(c.name, pose(m, c, c.start + 0.37 * c.duration)) for c in m.clips]
        # Root motion would walk out of frame: recentre each shot horizontally.
        for _, p in shots:
            p[:, [0, 2]] -= (p.min(0) + p.max(0))[[0, 2]] / 2
        lo = np.min([p.min(0) for _, p in shots], axis=0)
        hi = np.max([p.max(0) for _, p in shots], axis=0)
        tiles = []
        for name, q in shots[:per_row]:
            size = (hi - lo).max() / 2
            mid = (lo[1] + hi[1]) / 2
            b = np.array([[-size, mid - size, -size], [size, mid + size, size]])
            img = Image.fromarray(r.render(q, m.mesh.triangles, cols[0], bounds=b))
            ImageDraw.Draw(img).text((6, 4), f"{m.name}: {name}", fill=(20, 20, 30))
            tiles.append(img)
        rows.append(tiles)
    sheet = Image.new("RGB", (tile * per_row, tile * len(rows)), (255, 255, 255))
    for i, tiles in enumerate(rows):
        for k, img in enumerate(tiles):
            sheet.paste(img, (k * tile, i * tile))
    sheet.save(path, optimize=True)
