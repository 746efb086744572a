"""Offscreen rendering of skinned models with GPU LBS or DQS skinning.

Vertices are expanded per face corner (so per-face material colours stay sharp); per frame
the CPU computes one skinning transform per joint (forward kinematics) and uploads them as
a float texture; the vertex shader does the per-vertex work. Modes: ``shaded`` (material
or vertex colours), ``weights`` (heat map of one joint), ``junction`` (faces of a mix's
junction in red, found by the ``extras.skinmixer == "junction"`` tag of their material).
"""

from __future__ import annotations

import numpy as np

from skinmixer.model import Model
from skinmixer.skinning import dual_quaternions, global_transforms, lbs, local_poses, skinning_matrices
from skinmixer.textures import BaseColor, srgb_to_linear
from skinmixer_shaders import source

from .context import headless


def _face_colors(model: Model, mode: str) -> np.ndarray:
    cols = []
    for m in model.materials.materials:
        base = m.get("pbrMetallicRoughness", {}).get("baseColorFactor", [0.8, 0.8, 0.8, 1])[:3]
        if mode == "junction":
            base = ([0.9, 0.2, 0.15] if isinstance(m.get("extras"), dict) and m["extras"].get("skinmixer") == "junction"
                    else [0.75, 0.75, 0.75])
        cols.append(base)
    cols.append([0.8, 0.8, 0.8])
    return np.array(cols, dtype=np.float64)[model.mesh.face_material]


def _view(yaw: float, pitch: float) -> np.ndarray:
    y, p = np.radians(yaw), np.radians(pitch)
    ry = np.array([[np.cos(y), 0, np.sin(y)], [0, 1, 0], [-np.sin(y), 0, np.cos(y)]])
    rx = np.array([[1, 0, 0], [0, np.cos(p), -np.sin(p)], [0, np.sin(p), np.cos(p)]])
    return rx @ ry


def camera(size, bounds, yaw: float = 35.0, pitch: float = 12.0) -> tuple[np.ndarray, np.ndarray]:
    """(4, 4) model-view-projection (orthographic) of a ``size`` (width, height) frame that
    frames ``bounds`` ((3,), (3,)) seen from ``yaw`` / ``pitch`` degrees, and its (3, 3) view
    rotation."""
    rot = _view(yaw, pitch)
    lo, hi = np.asarray(bounds[0]), np.asarray(bounds[1])
    centre = (lo + hi) / 2
    corners = np.array([[x, y, z] for x in (lo[0], hi[0]) for y in (lo[1], hi[1]) for z in (lo[2], hi[2])])
    ext = np.abs((corners - centre) @ rot.T).max(axis=0) * 1.08
    aspect = size[0] / size[1]
    scale = max(ext[0] / aspect, ext[1], 1e-9)
    mvp = np.eye(4)
    mvp[:3, :3] = rot / scale
    mvp[0] /= aspect
    mvp[:3, 3] = -(rot @ centre) / scale
    mvp[0, 3] /= aspect
    mvp[2] *= -0.5 * scale / max(ext[2], 1e-9)
    return mvp, rot


def project(size, points: np.ndarray, bounds, yaw: float = 35.0, pitch: float = 12.0) -> np.ndarray:
    """(n, 2) pixel positions (x right, y down, from the top-left corner) of model-space
    ``points`` (n, 3) in a ``size`` frame drawn with the same ``bounds`` and angles."""
    mvp, _ = camera(size, bounds, yaw, pitch)
    ndc = np.asarray(points, dtype=np.float64) @ mvp[:3, :3].T + mvp[:3, 3]
    return np.stack([(ndc[:, 0] + 1) * size[0] / 2, (1 - ndc[:, 1]) * size[1] / 2], axis=1)


class Renderer:
    """Draws one model; reuse it for many frames.

    Parameters
    ----------
    model : Model
    size : (width, height) in pixels
    ctx : an existing moderngl context (default: a new headless one)
    """

    def __init__(self, model: Model, size=(512, 512), ctx=None, defines: dict | None = None):
        import moderngl

        self.ctx = ctx or headless()
        self.model = model
        self.size = tuple(int(x) for x in size)
        self.fbo = self.ctx.framebuffer(self.ctx.renderbuffer(self.size), self.ctx.depth_renderbuffer(self.size))
        self.progs = {kind: self.ctx.program(vertex_shader=source(f"skin_{kind}.vert", defines),
                                             fragment_shader=source("shade.frag"),
                                             varyings=["v_pos"])
                      for kind in ("lbs", "dqs")}
        self.lines = self.ctx.program(vertex_shader=source("lines.vert"), fragment_shader=source("lines.frag"))
        mesh = model.mesh
        # Corners grouped by material, so each material is one draw with its texture bound.
        self.face_order = np.argsort(mesh.face_material, kind="stable")
        corners = mesh.triangles[self.face_order].reshape(-1)
        self.corner_order = np.argsort(np.repeat(self.face_order, 3) * 3 + np.tile(np.arange(3), mesh.n_faces),
                                       kind="stable")
        self.n = len(corners)
        nrm = mesh.normals if mesh.normals is not None else np.zeros_like(mesh.positions)
        bc = BaseColor(model)
        fm = mesh.face_material[self.face_order]
        uv = np.zeros((self.n, 2))
        self.groups = []
        for m in np.unique(fm):
            faces = np.nonzero(fm == m)[0]
            start, count = 3 * int(faces[0]), 3 * len(faces)
            tex = bc.image_bytes(int(m))
            texture = None
            if tex is not None and tex[1] < len(mesh.uvs):
                img, uv_set = tex
                uv[start:start + count] = mesh.uvs[uv_set][corners[start:start + count]]
                texture = self.ctx.texture(img.size, 4, img.tobytes())
                texture.build_mipmaps()
                texture.filter = (moderngl.LINEAR_MIPMAP_LINEAR, moderngl.LINEAR)
            self.groups.append((start, count, texture))
        self.corners = corners
        self.bufs = {
            "in_pos": self.ctx.buffer(mesh.positions[corners].astype("f4").tobytes()),
            "in_nrm": self.ctx.buffer(nrm[corners].astype("f4").tobytes()),
            "in_uv": self.ctx.buffer(uv.astype("f4").tobytes()),
            "in_joints": self.ctx.buffer(np.pad(model.skin.joints, ((0, 0), (0, max(0, 4 - model.skin.joints.shape[1]))))
                                         [:, :4][corners].astype("i4").tobytes()),
            "in_weights": self.ctx.buffer(np.pad(model.skin.weights, ((0, 0), (0, max(0, 4 - model.skin.weights.shape[1]))))
                                          [:, :4][corners].astype("f4").tobytes()),
        }
        self.set_mode("shaded")
        J = model.skeleton.n_joints
        self.bones = self.ctx.texture((5, J), 4, dtype="f4")
        self.bones.filter = (moderngl.NEAREST, moderngl.NEAREST)
        self.vaos = {}
        for kind, prog in self.progs.items():
            self.vaos[kind] = self.ctx.vertex_array(prog, [
                (self.bufs["in_pos"], "3f", "in_pos"), (self.bufs["in_nrm"], "3f", "in_nrm"),
                (self.bufs["in_col"], "3f", "in_col"), (self.bufs["in_joints"], "4i", "in_joints"),
                (self.bufs["in_weights"], "4f", "in_weights"), (self.bufs["in_uv"], "2f", "in_uv")])
        self.line_buf = self.ctx.buffer(reserve=max(1, 24 * J))
        self.line_vao = self.ctx.vertex_array(self.lines, [(self.line_buf, "3f", "in_pos")])

    def set_mode(self, mode: str):
        """``shaded`` (base colour factor x vertex colour, the texture sampled per pixel),
        ``junction`` (the junction in red, everything else grey, no textures)."""
        mesh = self.model.mesh
        F = mesh.n_faces
        faces = np.repeat(self.face_order, 3)
        if mode == "shaded":
            cols = BaseColor(self.model).at(faces, np.tile(np.eye(3), (F, 1)), texture=False)[:, :3]
        else:
            cols = srgb_to_linear(_face_colors(self.model, "junction")[faces])
        self.textured = mode == "shaded"
        data = cols.astype("f4").tobytes()
        if "in_col" in self.bufs:
            self.bufs["in_col"].write(data)
        else:
            self.bufs["in_col"] = self.ctx.buffer(data)

    def matrices(self, clip=None, time: float = 0.0) -> np.ndarray:
        """(J, 4, 4) skinning matrices at ``time`` of ``clip`` (name or Clip; None = rest)."""
        sk = self.model.skeleton
        if isinstance(clip, str):
            clip = self.model.clip(clip)
        T, R, S = local_poses(sk, clip, [time])
        return skinning_matrices(sk, global_transforms(sk, T, R, S)[0]), global_transforms(sk, T, R, S)[0]

    def _upload(self, M: np.ndarray, kind: str):
        J = len(M)
        tex = np.zeros((J, 5, 4), dtype=np.float32)
        if kind == "lbs":
            tex[:, :3] = M[:, :3, :4]
        else:
            qr, qd, stretch = dual_quaternions(M)
            tex[:, 0], tex[:, 1] = qr, qd
            tex[:, 2:5, :3] = stretch
        self.bones.write(tex.tobytes())

    def skinned_positions(self, clip=None, time: float = 0.0, skinning: str = "lbs") -> np.ndarray:
        """(3F, 3) GPU-skinned corner positions read back by transform feedback."""
        M, _ = self.matrices(clip, time)
        self._upload(M, skinning)
        self.fbo.use()                   # without a framebuffer, feedback silently returns zeros
        out = self.ctx.buffer(reserve=self.n * 12)
        self.bones.use(0)
        self.progs[skinning]["u_bones"].value = 0
        self.vaos[skinning].transform(out, mode=self.ctx.POINTS)
        # Back in the model's corner order (the buffers are grouped by material).
        return np.frombuffer(out.read(), dtype=np.float32).reshape(-1, 3).astype(np.float64)[self.corner_order]

    def camera(self, bounds, yaw: float = 35.0, pitch: float = 12.0) -> tuple[np.ndarray, np.ndarray]:
        """:func:`camera` for this renderer's size."""
        return camera(self.size, bounds, yaw, pitch)

    def project(self, points: np.ndarray, bounds, yaw: float = 35.0, pitch: float = 12.0) -> np.ndarray:
        """:func:`project` for this renderer's size."""
        return project(self.size, points, bounds, yaw, pitch)

    def render(self, clip=None, time: float = 0.0, skinning: str = "lbs", yaw: float = 35.0, pitch: float = 12.0,
               bounds=None, heat_joint: int = -1, skeleton: bool = False) -> np.ndarray:
        """(H, W, 3) uint8 image; ``bounds`` (lo, hi) frames the camera (default: this pose's bbox)."""
        M, G = self.matrices(clip, time)
        self._upload(M, skinning)
        if bounds is None:
            p = lbs(self.model.mesh.positions, self.model.skin, M)
            bounds = (p.min(0), p.max(0))
        mvp, rot = self.camera(bounds, yaw, pitch)
        prog = self.progs[skinning]
        prog["u_mvp"].write(mvp.T.astype("f4").tobytes())
        prog["u_view_rot"].write(rot.T.astype("f4").tobytes())
        prog["u_heat_joint"].value = float(heat_joint)
        prog["u_bones"].value = 0
        self.bones.use(0)
        self.fbo.use()
        self.ctx.enable(self.ctx.DEPTH_TEST)
        self.fbo.clear(0.93, 0.94, 0.96, 1.0, depth=1.0)
        prog["u_base"].value = 1
        for start, count, texture in self.groups:
            use = texture is not None and self.textured
            prog["u_has_tex"].value = 1 if use else 0
            if use:
                texture.use(1)
            self.vaos[skinning].render(first=start, vertices=count)
        if skeleton:
            sk = self.model.skeleton
            seg = [(G[j, :3, 3], G[sk.parents[j], :3, 3]) for j in range(sk.n_joints) if sk.parents[j] >= 0]
            if seg:
                self.ctx.disable(self.ctx.DEPTH_TEST)      # the skeleton shows through the skin
                self.line_buf.write(np.array(seg, dtype="f4").tobytes())
                self.lines["u_mvp"].write(mvp.T.astype("f4").tobytes())
                self.line_vao.render(self.ctx.LINES, vertices=2 * len(seg))
        w, h = self.size
        return np.frombuffer(self.fbo.read(components=3), dtype=np.uint8).reshape(h, w, 3)[::-1].copy()


def render_frames(model: Model, clip=None, frames: int = 1, size=(512, 512), skinning: str = "lbs",
                  mode: str = "shaded", **kw) -> np.ndarray:
    """A row of ``frames`` evenly spaced frames of a clip (one image), the camera fixed on all of them."""
    r = Renderer(model, size, **{k: kw.pop(k) for k in ("ctx", "defines") if k in kw})
    if mode != "shaded":
        r.set_mode(mode)
    if isinstance(clip, str):
        clip = model.clip(clip)
    times = [0.0] if clip is None else list(np.linspace(clip.start, clip.end, frames)) if frames > 1 else [clip.start]
    pts = [lbs(model.mesh.positions, model.skin, r.matrices(clip, t)[0]) for t in times]
    # Root motion would walk out of frame: frame the union of all poses.
    bounds = (np.min([p.min(0) for p in pts], axis=0), np.max([p.max(0) for p in pts], axis=0))
    return np.hstack([r.render(clip, t, skinning, bounds=bounds, **kw) for t in times])
