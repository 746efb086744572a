"""Write a :class:`~skinmixer.model.Model` as a valid glb.

Layout of the output (what engines and the Khronos validator expect):

* the skeleton as a node tree (joint ``j`` is ``nodes[j]``), one skin listing every joint
  with float inverse bind matrices, and the skinned mesh node at the scene root;
* one mesh, one primitive per material, all primitives sharing the vertex attributes
  (so vertices on a material border stay shared, and a read-back gives the same mesh);
* weights sorted, capped to 4 per vertex and renormalized *in float32*, so each sum is
  1 within the validator's 2e-7 per weight (a vertex with no weight gets 1 on joint 0);
  ``JOINTS_0`` as u8 or u16;
* one animation per clip, LINEAR / STEP / CUBICSPLINE samplers as the clip has them,
  keyframe-time accessors shared between tracks with equal times, min / max set;
* materials, textures, samplers and images carried through.

The same model always gives the same bytes (no timestamps, stable ordering).
"""

from __future__ import annotations

import json
import struct
from pathlib import Path

import numpy as np

from ..keyframes import sample_track
from ..model import Materials, Model, MorphTrack, cap_influences
from ..outputs import write_together
from ..transforms import invert_affine, quat_normalize

ARRAY_BUFFER, ELEMENT_ARRAY_BUFFER = 34962, 34963
MAX_WRITE_INFLUENCES = 4


class _Builder:
    """Accumulates 4-byte aligned buffer views and accessors into one BIN chunk."""

    def __init__(self):
        self.blob = bytearray()
        self.views: list[dict] = []
        self.accessors: list[dict] = []
        self._shared: dict[bytes, int] = {}

    def view(self, data: bytes, target: int | None = None) -> int:
        pad = (-len(self.blob)) % 4
        self.blob += b"\0" * pad
        v = {"buffer": 0, "byteOffset": len(self.blob), "byteLength": len(data)}
        if target is not None:
            v["target"] = target
        self.blob += data
        self.views.append(v)
        return len(self.views) - 1

    def accessor(self, array: np.ndarray, atype: str, ctype: int, target: int | None = None,
                 minmax: bool = False, share: bool = False, normalized: bool = False) -> int:
        data = np.ascontiguousarray(array).tobytes()
        key = data + atype.encode() + struct.pack("<I", ctype)
        if share and key in self._shared:
            return self._shared[key]
        acc = {"bufferView": self.view(data, target), "componentType": ctype,
               "count": int(array.shape[0]), "type": atype}
        if normalized:
            acc["normalized"] = True
        if minmax:
            flat = array.reshape(array.shape[0], -1)
            acc["min"] = [_num(x) for x in flat.min(axis=0)]
            acc["max"] = [_num(x) for x in flat.max(axis=0)]
        self.accessors.append(acc)
        if share:
            self._shared[key] = len(self.accessors) - 1
        return len(self.accessors) - 1


def _num(x) -> float | int:
    x = float(x)
    return int(x) if x.is_integer() and abs(x) < 2**53 else x


def _cap_weights(joints: np.ndarray, weights: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``JOINTS_0`` / ``WEIGHTS_0`` of (V, K) influences.

    Returns
    -------
    joints : (V, 4) int, weights : (V, 4) float32: the 4 largest, summing to 1 in float32.
    """
    j, w = cap_influences(joints, weights, MAX_WRITE_INFLUENCES)
    # glTF requires the weights of a skinned vertex to sum to 1: a vertex with no weight
    # left is bound to joint 0 (j is already 0 there) rather than written as zeros.
    w[w.sum(axis=1) == 0, 0] = 1.0
    w32 = w.astype(np.float32)
    # Put the float32 rounding residual on the largest weight.
    residual = 1.0 - w32.astype(np.float64).sum(axis=1)
    w32[:, 0] = (w32[:, 0].astype(np.float64) + residual).astype(np.float32)
    j = np.where(w32 > 0, j, 0)
    return j, w32


def _node_trs(t, r, s) -> dict:
    out = {}
    if np.any(t != 0):
        out["translation"] = [_num(x) for x in t]
    if np.any(r != [0, 0, 0, 1]):
        out["rotation"] = [_num(x) for x in quat_normalize(r)]
    if np.any(s != 1):
        out["scale"] = [_num(x) for x in s]
    return out


def _unit32(v: np.ndarray) -> np.ndarray:
    n = np.linalg.norm(v, axis=1, keepdims=True)
    v = np.where(n > 1e-12, v / np.where(n > 1e-12, n, 1.0), [0.0, 0.0, 1.0]).astype(np.float32)
    return v / np.linalg.norm(v, axis=1, keepdims=True).astype(np.float32)


def to_glb_bytes(model: Model, generator: str | None = None) -> bytes:
    """Serialize ``model`` to glb bytes (see the module docstring for the layout)."""
    from .. import __version__

    b = _Builder()
    sk, mesh = model.skeleton, model.mesh
    J = sk.n_joints
    nodes, scene_nodes, skeleton_root = _skeleton_nodes(model)
    ibm = invert_affine(sk.bind_matrices)
    ibm[:, 3] = [0, 0, 0, 1]
    ibm_acc = b.accessor(ibm.transpose(0, 2, 1).reshape(J, 16).astype(np.float32), "MAT4", 5126)
    gmesh = _mesh(b, model)
    mesh_node = len(nodes)
    nodes.append({"name": model.name, "mesh": 0, "skin": 0})
    scene_nodes.append(mesh_node)
    gltf: dict = {
        "asset": {"version": "2.0", "generator": generator or f"skinmixer {__version__}"},
        "scene": 0,
        "scenes": [{"name": model.name, "nodes": scene_nodes}],
        "nodes": nodes,
        "meshes": [gmesh],
        "skins": [{"name": model.name, "inverseBindMatrices": ibm_acc, "joints": list(range(J)),
                   "skeleton": skeleton_root}],
    }
    animations = [_animation(b, clip, mesh_node, len(mesh.morph_targets),
                             np.array([t.weight for t in mesh.morph_targets])) for clip in model.clips]
    animations = [a for a in animations if a["channels"]]
    if animations:
        gltf["animations"] = animations
    gltf.update(_materials(b, model.materials))
    return _glb(gltf, b)


def _skeleton_nodes(model: Model) -> tuple[list[dict], list[int], int]:
    """The joints as nodes ``0 .. J-1``, the scene's root nodes and the skin's skeleton root."""
    sk = model.skeleton
    J = sk.n_joints
    nodes: list[dict] = []
    kids = sk.children()
    for j in range(J):
        node = {"name": sk.names[j]}
        if kids[j]:
            node["children"] = kids[j]
        node.update(_node_trs(sk.translations[j], sk.rotations[j], sk.scales[j]))
        nodes.append(node)
    roots = [j for j in range(J) if sk.parents[j] < 0]
    scene_nodes = list(roots)
    skeleton_root = roots[0]
    if len(roots) > 1:   # glTF wants a common root for a skin's joints
        nodes.append({"name": f"{model.name}_skeleton", "children": roots})
        skeleton_root = len(nodes) - 1
        scene_nodes = [skeleton_root]
    return nodes, scene_nodes, skeleton_root


def _mesh(b: _Builder, model: Model) -> dict:
    """The one glTF mesh: shared vertex attributes and morph targets, a primitive per material."""
    mesh, skin = model.mesh, model.skin
    pos = mesh.positions.astype(np.float32)
    attrs = {"POSITION": b.accessor(pos, "VEC3", 5126, ARRAY_BUFFER, minmax=True)}
    if mesh.normals is not None:
        attrs["NORMAL"] = b.accessor(_unit32(mesh.normals), "VEC3", 5126, ARRAY_BUFFER)
    for k, uv in enumerate(mesh.uvs):
        attrs[f"TEXCOORD_{k}"] = b.accessor(uv.astype(np.float32), "VEC2", 5126, ARRAY_BUFFER)
    for k, c in enumerate(mesh.colors):
        attrs[f"COLOR_{k}"] = b.accessor(np.clip(c, 0, 1).astype(np.float32), "VEC4", 5126, ARRAY_BUFFER)
    jw, ww = _cap_weights(skin.joints, skin.weights)
    jtype, jdtype = (5121, np.uint8) if model.skeleton.n_joints <= 256 else (5123, np.uint16)
    attrs["JOINTS_0"] = b.accessor(jw.astype(jdtype), "VEC4", jtype, ARRAY_BUFFER)
    attrs["WEIGHTS_0"] = b.accessor(ww, "VEC4", 5126, ARRAY_BUFFER)
    targets = []
    for t in mesh.morph_targets:
        tgt = {"POSITION": b.accessor(t.positions.astype(np.float32), "VEC3", 5126, ARRAY_BUFFER, minmax=True)}
        if t.normals is not None:
            tgt["NORMAL"] = b.accessor(t.normals.astype(np.float32), "VEC3", 5126, ARRAY_BUFFER)
        targets.append(tgt)
    itype, idtype = (5123, np.uint16) if mesh.n_vertices < 65535 else (5125, np.uint32)
    primitives = []
    for m in sorted(set(mesh.face_material.tolist()), key=lambda m: (m < 0, m)):
        faces = mesh.triangles[mesh.face_material == m]
        prim = {"attributes": dict(attrs),
                "indices": b.accessor(faces.reshape(-1, 1).astype(idtype), "SCALAR", itype, ELEMENT_ARRAY_BUFFER),
                "mode": 4}
        if m >= 0:
            prim["material"] = int(m)
        if targets:
            prim["targets"] = targets
        primitives.append(prim)
    gmesh = {"name": model.name, "primitives": primitives}
    if targets:
        gmesh["weights"] = [_num(t.weight) for t in mesh.morph_targets]
        gmesh["extras"] = {"targetNames": [t.name for t in mesh.morph_targets]}
    return gmesh


def _materials(b: _Builder, mats: Materials) -> dict:
    """The root's materials, textures, samplers, images (into the BIN chunk) and extensionsUsed."""
    out: dict = {}
    if mats.materials:
        out["materials"] = mats.materials
    if mats.textures:
        out["textures"] = mats.textures
    if mats.samplers:
        out["samplers"] = mats.samplers
    if mats.images:
        images = []
        for img in mats.images:
            entry = {"bufferView": b.view(img.data), "mimeType": img.mime_type}
            if img.name:
                entry["name"] = img.name
            images.append(entry)
        out["images"] = images
    if mats.extensions:
        out["extensionsUsed"] = list(mats.extensions)
    return out


def _glb(gltf: dict, b: _Builder) -> bytes:
    """The glb container: header, JSON chunk (the buffer's views and accessors added), BIN chunk."""
    pad = (-len(b.blob)) % 4
    b.blob += b"\0" * pad
    gltf["accessors"] = b.accessors
    gltf["bufferViews"] = b.views
    gltf["buffers"] = [{"byteLength": len(b.blob)}]
    text = json.dumps(gltf, separators=(",", ":"), ensure_ascii=False, allow_nan=False).encode("utf-8")
    text += b" " * ((-len(text)) % 4)
    total = 12 + 8 + len(text) + 8 + len(b.blob)
    return b"".join([struct.pack("<III", 0x46546C67, 2, total),
                     struct.pack("<II", len(text), 0x4E4F534A), text,
                     struct.pack("<II", len(b.blob), 0x004E4942), bytes(b.blob)])


def _animation(b: _Builder, clip, mesh_node: int, n_targets: int, defaults: np.ndarray) -> dict:
    samplers, channels = [], []
    for tr in sorted(clip.tracks, key=lambda t: (t.joint, ("translation", "rotation", "scale").index(t.path))):
        times = tr.times.astype(np.float32)
        if times.size > 1 and (np.diff(times) <= 0).any():
            raise ValueError(f"clip {clip.name!r}: keyframe times collapse in float32")
        values = tr.values
        if tr.path == "rotation":
            values = values.copy()
            if tr.interpolation == "CUBICSPLINE":
                values[:, 1] = quat_normalize(values[:, 1])
            else:
                values = quat_normalize(values)
        width = values.shape[-1]
        out = values.reshape(-1, width).astype(np.float32)
        samplers.append({
            "input": b.accessor(times[:, None], "SCALAR", 5126, minmax=True, share=True),
            "interpolation": tr.interpolation,
            "output": b.accessor(out, "VEC4" if width == 4 else "VEC3", 5126)})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": int(tr.joint), "path": tr.path}})
    if clip.morph_tracks and n_targets:
        times, values, interp = _merge_morph_tracks(clip.morph_tracks, n_targets, defaults)
        samplers.append({
            "input": b.accessor(times.astype(np.float32)[:, None], "SCALAR", 5126, minmax=True, share=True),
            "interpolation": interp,
            "output": b.accessor(values.reshape(-1, 1).astype(np.float32), "SCALAR", 5126)})
        channels.append({"sampler": len(samplers) - 1, "target": {"node": mesh_node, "path": "weights"}})
    return {"name": clip.name, "samplers": samplers, "channels": channels}


def _merge_morph_tracks(tracks: list[MorphTrack], n_targets: int, defaults: np.ndarray):
    """One (K, n_targets) weight track for the single output mesh."""
    if len(tracks) == 1 and np.array_equal(tracks[0].targets, np.arange(n_targets)):
        t = tracks[0]
        return t.times, t.values, t.interpolation
    times = np.unique(np.concatenate([t.times for t in tracks]))
    values = np.repeat(defaults[None], times.size, axis=0)
    for t in tracks:
        values[:, t.targets] = sample_track(t, times)
    step = all(t.interpolation == "STEP" for t in tracks)
    return times, values, "STEP" if step else "LINEAR"


def write(model: Model, path, generator: str | None = None) -> None:
    """Write ``model`` to ``path`` atomically (a temporary file in the same folder, renamed)."""
    write_together({Path(path): to_glb_bytes(model, generator)})
