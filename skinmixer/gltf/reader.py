"""Read a glb / glTF file into a :class:`~skinmixer.model.Model`.

What real character files do, and how it is handled:

* several meshes, primitives and skins are merged into one mesh with per-face material
  ids; primitives that share their vertex accessors share their vertices;
* skins that disagree on a joint's inverse bind matrix by a rigid offset are reconciled
  by moving that skin's vertices (the offset must be the same for all its joints);
* meshes without a skin under a joint node (robot arms) become weight 1 on that joint;
* non-joint ancestors of the skeleton (COLLADA's Z_UP node, Blender's Armature node) are
  folded into the root joints when they are static similarities, else become joints;
* the skinned node's own transform is ignored, as the specification requires;
* ``JOINTS_n`` / ``WEIGHTS_n`` sets of any count, normalized integer weights, weight sums
  off 1 (renormalized, one warning), non-indexed geometry (welded where every attribute
  agrees), strips and fans, sparse accessors, LINEAR / STEP / CUBICSPLINE samplers,
  morph targets and their weight tracks.
"""

from __future__ import annotations

import copy
import heapq
import logging
from pathlib import Path

import numpy as np

from ..errors import GltfError, UnsupportedError
from ..model import (Clip, Image, Materials, Mesh, Model, MorphTarget, MorphTrack, Skeleton,
                     Skin, Track)
from ..transforms import decompose_matrix, invert_affine, quat_mul, quat_normalize
from .accessors import FLOAT, read_accessor
from .document import Document, load_document, resolve_uri
from .scene import NodeGraph, read_nodes
from ..geometry.normals import vertex_normals as _vertex_normals

log = logging.getLogger("skinmixer.gltf")

MAX_VERTICES = 10_000_000
MAX_JOINTS = 1 << 16
U8_U16 = (5121, 5123)
SNORM = (5120, 5121, 5122, 5123)


class _Warnings:
    """Logs each kind of warning once per file."""

    def __init__(self, path: str):
        self.path, self.seen = path, set()

    def __call__(self, key: str, message: str):
        if key not in self.seen:
            self.seen.add(key)
            log.warning("%s: %s", self.path, message)


def read(path) -> Model:
    """Load a rigged model from a .glb or .gltf file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Model

    Raises
    ------
    GltfError
        The file is malformed, unsupported, or has no skeleton. The message names the
        file and the JSON location.
    """
    doc = load_document(path)
    try:
        with np.errstate(all="ignore"):   # overflow is detected and reported, not warned about
            return _Reader(doc).model()
    except (GltfError, RecursionError, MemoryError) as e:
        if isinstance(e, GltfError):
            raise
        raise GltfError(doc.path, "", f"file is too large or too deeply nested ({e.__class__.__name__})") from None


class _Reader:
    def __init__(self, doc: Document):
        self.doc = doc
        self.warn = _Warnings(doc.path)
        self.g: NodeGraph = read_nodes(doc)

    # -- skeleton ---------------------------------------------------------------------------
    def model(self) -> Model:
        doc, g = self.doc, self.g
        nodes = doc.array("nodes")
        scene = set(self.g.in_scene)
        mesh_nodes = [i for i in g.in_scene if "mesh" in nodes[i]]
        skins = doc.array("skins")
        self.skin_joints: dict[int, list[int]] = {}
        self.skin_ibms: dict[int, np.ndarray] = {}
        for i in mesh_nodes:
            if "skin" in nodes[i]:
                doc.get("skins", nodes[i]["skin"], f"nodes[{i}].skin")
                k = nodes[i]["skin"]
                if k not in self.skin_joints:
                    self._read_skin(k, skins[k], scene)
        animated = self._animated_nodes()
        joint_set: set[int] = set()
        for js in self.skin_joints.values():
            joint_set.update(js)
        # Animated nodes above a skin's joints or above a rigid mesh drive what we see.
        rigid = [i for i in mesh_nodes if "skin" not in nodes[i]]
        for i in list(joint_set) + rigid:
            for a in [i] + g.ancestors(i):
                if a in animated and (a != i or a in rigid):
                    joint_set.add(a)
        if not joint_set:
            raise GltfError(doc.path, "skins", "no skin and no animated node: not a rigged model")
        self._close_paths(joint_set)
        self._fold_roots(joint_set)
        self.order = self._joint_order(joint_set)
        self.jindex = {n: k for k, n in enumerate(self.order)}
        if len(self.order) > MAX_JOINTS:
            raise GltfError(doc.path, "skins", f"{len(self.order)} joints exceed the limit of {MAX_JOINTS}")
        skeleton = self._skeleton()
        self.skeleton = skeleton
        mesh, skin = self._geometry(mesh_nodes)
        clips = self._clips()
        model = Model(Path(doc.path).stem, mesh, skeleton, skin, clips, self.materials_out)
        _check_finite(doc, model)
        return model

    def _read_skin(self, k: int, skin: dict, scene: set):
        doc = self.doc
        where = f"skins[{k}]"
        joints = doc.index_list(skin, where, "joints", "nodes")
        if not joints:
            raise doc.error(f"{where}.joints", "is empty")
        if len(set(joints)) != len(joints):
            raise doc.error(f"{where}.joints", "lists a node twice")
        for m, j in enumerate(joints):
            if j not in scene:
                raise doc.error(f"{where}.joints[{m}]", f"nodes[{j}] is not in the scene")
        if "inverseBindMatrices" in skin:
            ibm = read_accessor(doc, skin["inverseBindMatrices"], f"{where}.inverseBindMatrices",
                                ("MAT4",), FLOAT)
            if ibm.shape[0] < len(joints):
                raise doc.error(f"{where}.inverseBindMatrices", f"has {ibm.shape[0]} matrices for {len(joints)} joints")
            ibm = ibm[: len(joints)].reshape(-1, 4, 4).transpose(0, 2, 1)   # column-major
            bad = np.abs(ibm[:, 3] - [0, 0, 0, 1]).max(axis=1) > 1e-5
            det = np.linalg.det(ibm[:, :3, :3])
            scale = np.abs(ibm[:, :3, :3]).max(axis=(1, 2)) ** 3
            bad |= ~(np.abs(det) > 1e-12 * np.maximum(scale, 1e-300))
            if bad.any():
                raise doc.error(f"{where}.inverseBindMatrices", f"matrix {int(np.argmax(bad))} is not an invertible affine matrix")
            ibm[:, 3] = [0, 0, 0, 1]
        else:
            ibm = np.tile(np.eye(4), (len(joints), 1, 1))
        self.skin_joints[k] = joints
        self.skin_ibms[k] = ibm

    def _animated_nodes(self) -> set[int]:
        out = set()
        doc = self.doc
        for a, anim in enumerate(doc.array("animations")):
            channels = anim.get("channels", [])
            if not isinstance(channels, list):
                raise doc.error(f"animations[{a}].channels", "must be an array")
            for c, ch in enumerate(channels):
                target = ch.get("target") if isinstance(ch, dict) else None
                if not isinstance(target, dict):
                    raise doc.error(f"animations[{a}].channels[{c}].target", "must be an object")
                if target.get("path") in ("translation", "rotation", "scale") and "node" in target:
                    doc.get("nodes", target["node"], f"animations[{a}].channels[{c}].target.node")
                    out.add(target["node"])
        return out

    def _close_paths(self, joint_set: set[int]):
        """Add every node lying between two joints (a non-joint node inside the hierarchy)."""
        for j in list(joint_set):
            chain = []
            for a in self.g.ancestors(j):
                if a in joint_set:
                    joint_set.update(chain)
                    break
                chain.append(a)

    def _fold_roots(self, joint_set: set[int]):
        """Decide how the static ancestors above each root joint enter the skeleton.

        A similarity (rotation, translation, uniform scale) is folded into the root's
        rest transform and tracks; anything else makes the ancestors joints themselves.
        """
        self.root_fold: dict[int, np.ndarray] = {}
        changed = True
        while changed:
            changed = False
            for j in sorted(joint_set):
                p = int(self.g.parents[j])
                if p < 0 or p in joint_set:
                    continue
                above = self.g.world[p]
                _, _, s, ok = decompose_matrix(above)
                if ok and np.ptp(np.abs(s)) <= 1e-6 * np.abs(s).max() and (s > 0).all():
                    self.root_fold[j] = above
                else:
                    joint_set.update(self.g.ancestors(j))
                    changed = True
                    break
        self.root_fold = {j: m for j, m in self.root_fold.items()
                          if int(self.g.parents[j]) not in joint_set}

    def _joint_order(self, joint_set: set[int]) -> list[int]:
        """Topological order (parents first) that keeps the skins' joint order where it can."""
        rank: dict[int, int] = {}
        for js in self.skin_joints.values():
            for j in js:
                rank.setdefault(j, len(rank))
        key = {j: (rank.get(j, len(rank)), j) for j in joint_set}
        heap = [key[j] for j in joint_set if int(self.g.parents[j]) not in joint_set]
        heapq.heapify(heap)
        kids: dict[int, list[int]] = {}
        for j in joint_set:
            p = int(self.g.parents[j])
            if p in joint_set:
                kids.setdefault(p, []).append(j)
        order = []
        while heap:
            _, j = heapq.heappop(heap)
            order.append(j)
            for c in kids.get(j, []):
                heapq.heappush(heap, key[c])
        return order

    def _skeleton(self) -> Skeleton:
        g, nodes = self.g, self.doc.array("nodes")
        J = len(self.order)
        parents = np.array([self.jindex.get(int(g.parents[n]), -1) for n in self.order], dtype=np.int64)
        T, R, S = g.translations[self.order].copy(), g.rotations[self.order].copy(), g.scales[self.order].copy()
        self.fold_trs: dict[int, tuple] = {}
        for k, n in enumerate(self.order):
            if n in self.root_fold:
                ft, fr, fs, _ = decompose_matrix(self.root_fold[n])
                self.fold_trs[k] = (self.root_fold[n], fr, float(fs[0]))
                T[k] = (self.root_fold[n] @ np.append(T[k], 1.0))[:3]
                R[k] = quat_mul(fr, R[k])
                S[k] = fs[0] * S[k]
        bind = np.empty((J, 4, 4))
        have = np.zeros(J, dtype=bool)
        for k_skin, joints in self.skin_joints.items():
            inv = invert_affine(self.skin_ibms[k_skin])
            for m, n in enumerate(joints):
                k = self.jindex[n]
                if not have[k]:
                    bind[k], have[k] = inv[m], True
        for k, n in enumerate(self.order):
            if not have[k]:
                if not _invertible(g.world[n]):
                    raise self.doc.error(f"nodes[{n}]", "a joint outside every skin has a zero scale at rest")
                bind[k] = g.world[n]
        names, used = [], set()
        for k, n in enumerate(self.order):
            name = nodes[n].get("name")
            if not isinstance(name, str) or not name.strip():
                name = f"joint_{n}"
                self.warn("unnamed", "some joints have no name; named joint_<node index>")
            base, m = name, 1
            while name in used:
                name = f"{base}.{m:03d}"
                m += 1
            if name != base:
                self.warn("dupname", f"duplicate joint name {base!r} renamed {name!r}")
            used.add(name)
            names.append(name)
        return Skeleton(names, parents, T, quat_normalize(R), S, bind)

    # -- geometry ---------------------------------------------------------------------------
    def _skin_correction(self, k_skin: int) -> np.ndarray:
        """Rigid offset C mapping skin ``k_skin``'s mesh space onto the shared bind pose."""
        joints, ibm = self.skin_joints[k_skin], self.skin_ibms[k_skin]
        idx = [self.jindex[n] for n in joints]
        corr = self.skeleton.bind_matrices[idx] @ ibm
        ref = corr[0]
        scale = max(np.abs(ref[:3]).max(), 1e-12)
        off = np.abs(corr - ref).max(axis=(1, 2)) / scale
        if (off > 1e-4).any():
            bad = joints[int(np.argmax(off))]
            raise UnsupportedError(self.doc.path, f"skins[{k_skin}].inverseBindMatrices",
                                   f"disagrees with another skin on the bind pose of nodes[{bad}]")
        if np.abs(ref - np.eye(4)).max() <= 1e-9 * scale:
            return np.eye(4)   # the usual case; skip the float noise of bind @ ibm
        return ref

    def _geometry(self, mesh_nodes: list[int]):
        doc, nodes, g = self.doc, self.doc.array("nodes"), self.g
        self.mat_map: dict[int, int] = {}
        parts = []          # dicts of per-vertex arrays and faces
        morph_offsets: dict[int, tuple[int, int]] = {}
        n_targets = 0
        for n in mesh_nodes:
            node = nodes[n]
            m_index = node["mesh"]
            mesh = doc.get("meshes", m_index, f"nodes[{n}].mesh")
            if "skin" in node:
                k_skin = node["skin"]
                xform = self._skin_correction(k_skin)
                joint_map = np.array([self.jindex[j] for j in self.skin_joints[k_skin]], dtype=np.int64)
                bone = None
            else:
                bone = next((a for a in [n] + g.ancestors(n) if a in self.jindex), None)
                if bone is None:
                    self.warn(f"static{n}", f"nodes[{n}] is a mesh outside the skeleton and not skinned: dropped")
                    continue
                b = self.jindex[bone]
                if not (_invertible(g.world[bone]) and _invertible(g.world[n])):
                    self.warn(f"zero{n}", f"nodes[{n}] has a zero scale (an invisible mesh): dropped")
                    continue
                xform = self.skeleton.bind_matrices[b] @ invert_affine(g.world[bone]) @ g.world[n]
                joint_map = None
            n_mesh_targets = self._mesh_targets(mesh, m_index)
            if n_mesh_targets:
                morph_offsets[n] = (n_targets, n_mesh_targets)
            prims = mesh.get("primitives")
            if not isinstance(prims, list) or not prims:
                raise doc.error(f"meshes[{m_index}].primitives", "must be a non-empty array")
            shared: dict[str, int] = {}
            for p, prim in enumerate(prims):
                where = f"meshes[{m_index}].primitives[{p}]"
                if not isinstance(prim, dict):
                    raise doc.error(where, "must be an object")
                part = self._primitive(prim, where, xform, joint_map,
                                       None if bone is None else self.jindex[bone],
                                       n_targets if n_mesh_targets else None, n_mesh_targets)
                if part is None:
                    continue
                key = repr(sorted(prim.get("attributes", {}).items())) + repr(prim.get("targets"))
                if key in shared and "indices" in prim:
                    parts[shared[key]]["faces"].append((part["faces"][0][0], part["faces"][0][1]))
                    continue
                shared[key] = len(parts)
                parts.append(part)
            n_targets += n_mesh_targets
        self.morph_offsets = morph_offsets
        if not parts:
            raise GltfError(doc.path, "meshes", "no triangle geometry in the scene")
        return self._merge(parts, n_targets)

    def _mesh_targets(self, mesh: dict, m_index: int) -> int:
        prims = mesh.get("primitives") if isinstance(mesh.get("primitives"), list) else []
        counts = {len(p.get("targets", [])) if isinstance(p, dict) and isinstance(p.get("targets", []), list) else -1
                  for p in prims}
        if -1 in counts:
            raise self.doc.error(f"meshes[{m_index}].primitives", "targets must be an array")
        if len(counts) > 1:
            raise self.doc.error(f"meshes[{m_index}].primitives", "primitives have different numbers of morph targets")
        n = counts.pop() if counts else 0
        names = mesh.get("extras", {}).get("targetNames") if isinstance(mesh.get("extras"), dict) else None
        if not (isinstance(names, list) and len(names) == n and all(isinstance(s, str) for s in names)):
            names = [f"{mesh.get('name', 'mesh%d' % m_index)}.target{t}" for t in range(n)]
        weights = self.doc.numbers(mesh, f"meshes[{m_index}]", "weights", n, [0.0] * n) if n else []
        self.target_meta = getattr(self, "target_meta", [])
        self.target_meta.extend(zip(names, weights))
        return n

    def _primitive(self, prim: dict, where: str, xform: np.ndarray, joint_map, bone,
                   target_base, n_targets: int):
        doc = self.doc
        mode = doc.integer(prim, where, "mode", 4, maximum=6)
        if mode < 4:
            self.warn("mode", f"{where}: point and line primitives are skipped")
            return None
        attrs = prim.get("attributes")
        if not isinstance(attrs, dict) or "POSITION" not in attrs:
            raise doc.error(f"{where}.attributes", "must have POSITION")
        a = f"{where}.attributes"
        pos = read_accessor(doc, attrs["POSITION"], f"{a}.POSITION", ("VEC3",), FLOAT + (5120, 5121, 5122, 5123),
                            SNORM)
        nv = pos.shape[0]
        if nv > MAX_VERTICES:
            raise doc.error(f"{a}.POSITION", f"{nv} vertices exceed the limit of {MAX_VERTICES}")

        def attr(name, types, comps, norm):
            if name not in attrs:
                return None
            arr = read_accessor(doc, attrs[name], f"{a}.{name}", types, comps, norm)
            if arr.shape[0] != nv:
                raise doc.error(f"{a}.{name}", f"has {arr.shape[0]} elements but POSITION has {nv}")
            return arr

        nrm = attr("NORMAL", ("VEC3",), FLOAT, (5120, 5122))
        uvs, colors, k = [], [], 0
        while f"TEXCOORD_{k}" in attrs:
            uvs.append(attr(f"TEXCOORD_{k}", ("VEC2",), FLOAT + (5120, 5121, 5122, 5123), SNORM))
            k += 1
        k = 0
        while f"COLOR_{k}" in attrs:
            c = attr(f"COLOR_{k}", ("VEC3", "VEC4"), FLOAT, U8_U16)
            colors.append(np.hstack([c, np.ones((nv, 1))]) if c.shape[1] == 3 else c)
            k += 1
        # Influences
        if joint_map is not None:
            if "JOINTS_0" not in attrs or "WEIGHTS_0" not in attrs:
                raise doc.error(a, "a skinned primitive needs JOINTS_0 and WEIGHTS_0")
            js, ws, k = [], [], 0
            while f"JOINTS_{k}" in attrs or f"WEIGHTS_{k}" in attrs:
                if f"JOINTS_{k}" not in attrs or f"WEIGHTS_{k}" not in attrs:
                    raise doc.error(a, f"JOINTS_{k} and WEIGHTS_{k} must come together")
                jj = read_accessor(doc, attrs[f"JOINTS_{k}"], f"{a}.JOINTS_{k}", ("VEC4",), U8_U16, as_float=False)
                ww = attr(f"WEIGHTS_{k}", ("VEC4",), FLOAT, U8_U16)
                if jj.shape[0] != nv:
                    raise doc.error(f"{a}.JOINTS_{k}", f"has {jj.shape[0]} elements but POSITION has {nv}")
                js.append(jj)
                ws.append(ww)
                k += 1
            joints, weights = np.hstack(js), np.hstack(ws)
            if (weights < 0).any():
                self.warn("negw", "negative skin weights set to 0")
                weights = np.maximum(weights, 0.0)
            oob = (joints >= len(joint_map)) & (weights > 0)
            if oob.any():
                v = int(np.argwhere(oob)[0][0])
                raise doc.error(f"{a}.JOINTS_0", f"vertex {v} uses joint {int(joints[oob][0])} but the skin has {len(joint_map)}")
            joints = np.where(weights > 0, joints, 0)
            joints = joint_map[np.minimum(joints, len(joint_map) - 1)]
        else:
            joints = np.full((nv, 1), bone, dtype=np.int64)
            weights = np.ones((nv, 1))
        # Morph targets
        deltas = []
        if n_targets:
            for t, tgt in enumerate(prim.get("targets", [])):
                tw = f"{where}.targets[{t}]"
                if not isinstance(tgt, dict):
                    raise doc.error(tw, "must be an object")
                dp = np.zeros((nv, 3))
                dn = None
                if "POSITION" in tgt:
                    dp = read_accessor(doc, tgt["POSITION"], f"{tw}.POSITION", ("VEC3",), FLOAT, (5120, 5122))
                if "NORMAL" in tgt:
                    dn = read_accessor(doc, tgt["NORMAL"], f"{tw}.NORMAL", ("VEC3",), FLOAT, (5120, 5122))
                for arr, name in ((dp, "POSITION"), (dn, "NORMAL")):
                    if arr is not None and arr.shape[0] != nv:
                        raise doc.error(f"{tw}.{name}", f"has {arr.shape[0]} elements but POSITION has {nv}")
                deltas.append((dp, dn))
        # Faces
        if "indices" in prim:
            idx = read_accessor(doc, prim["indices"], f"{where}.indices", ("SCALAR",), (5121, 5123, 5125),
                                as_float=False)[:, 0]
            if idx.max() >= nv:
                raise doc.error(f"{where}.indices", f"index {int(idx.max())} is not below the vertex count {nv}")
        else:
            idx = np.arange(nv, dtype=np.int64)
        faces = _triangulate(doc, idx, mode, where)
        # Into the shared bind space
        lin = xform[:3, :3]
        pos = pos @ lin.T + xform[:3, 3]
        if nrm is not None:
            nlin = np.linalg.inv(lin).T
            nrm = nrm @ nlin.T
            nrm /= np.maximum(np.linalg.norm(nrm, axis=1, keepdims=True), 1e-20)
        deltas = [(dp @ lin.T, None if dn is None else dn @ np.linalg.inv(lin)) for dp, dn in deltas]
        material = -1
        if "material" in prim:
            doc.get("materials", prim["material"], f"{where}.material")
            material = self.mat_map.setdefault(prim["material"], len(self.mat_map))
        part = dict(pos=pos, nrm=nrm, uvs=uvs, colors=colors, joints=joints, weights=weights,
                    deltas=deltas, target_base=target_base, faces=[(faces, material)])
        if "indices" not in prim:
            part = _weld(part)
        return part

    def _merge(self, parts: list[dict], n_targets: int):
        nv = [p["pos"].shape[0] for p in parts]
        total = sum(nv)
        if total > MAX_VERTICES:
            raise GltfError(self.doc.path, "meshes", f"{total} vertices exceed the limit of {MAX_VERTICES}")
        offsets = np.concatenate([[0], np.cumsum(nv)])
        pos = np.vstack([p["pos"] for p in parts])
        normals = None
        if any(p["nrm"] is not None for p in parts):
            normals = np.vstack([p["nrm"] if p["nrm"] is not None else np.zeros((n, 3)) for p, n in zip(parts, nv)])
        n_uv = max(len(p["uvs"]) for p in parts)
        uvs = [np.vstack([p["uvs"][k] if k < len(p["uvs"]) else np.zeros((n, 2)) for p, n in zip(parts, nv)])
               for k in range(n_uv)]
        n_col = max(len(p["colors"]) for p in parts)
        colors = [np.vstack([p["colors"][k] if k < len(p["colors"]) else np.ones((n, 4)) for p, n in zip(parts, nv)])
                  for k in range(n_col)]
        tris, mats = [], []
        for p, off in zip(parts, offsets):
            for f, m in p["faces"]:
                tris.append(f + off)
                mats.append(np.full(f.shape[0], m, dtype=np.int64))
        tris, mats = np.vstack(tris), np.concatenate(mats)
        if normals is not None:
            missing = np.concatenate([np.full(n, p["nrm"] is None) for p, n in zip(parts, nv)])
            if missing.any():
                normals[missing] = _vertex_normals(pos, tris)[missing]
        # Influences: pad each part to the widest, merge, then sort and normalize.
        width = max(p["weights"].shape[1] for p in parts)
        J = np.vstack([np.pad(p["joints"], ((0, 0), (0, width - p["joints"].shape[1]))) for p in parts])
        W = np.vstack([np.pad(p["weights"], ((0, 0), (0, width - p["weights"].shape[1]))) for p in parts])
        skin = self._normalize_skin(J, W)
        targets = []
        meta = getattr(self, "target_meta", [])
        for t in range(n_targets):
            dp, dn = np.zeros((total, 3)), None
            for p, off, n in zip(parts, offsets, nv):
                base = p["target_base"]
                if base is not None and base <= t < base + len(p["deltas"]):
                    d = p["deltas"][t - base]
                    dp[off:off + n] = d[0]
                    if d[1] is not None:
                        dn = np.zeros((total, 3)) if dn is None else dn
                        dn[off:off + n] = d[1]
            targets.append(MorphTarget(meta[t][0], dp, dn, float(meta[t][1])))
        mesh = Mesh(pos, tris, mats, normals, uvs, colors, targets)
        self._materials()
        return mesh, skin

    def _normalize_skin(self, J: np.ndarray, W: np.ndarray) -> Skin:
        # Sum duplicate joints on a vertex, then sort by decreasing weight.
        order = np.argsort(J, axis=1, kind="stable")
        J = np.take_along_axis(J, order, 1)
        W = np.take_along_axis(W, order, 1)
        dup = np.zeros_like(W, dtype=bool)
        dup[:, 1:] = (J[:, 1:] == J[:, :-1]) & (W[:, 1:] > 0)
        if dup.any():
            for v, k in np.argwhere(dup):
                kk = k - 1
                while dup[v, kk]:
                    kk -= 1
                W[v, kk] += W[v, k]
                W[v, k] = 0.0
        order = np.argsort(-W, axis=1, kind="stable")
        J = np.take_along_axis(J, order, 1)
        W = np.take_along_axis(W, order, 1)
        J[W <= 0] = 0
        W[W <= 0] = 0.0
        s = W.sum(axis=1)
        zero = s <= 0
        if zero.any():
            self.warn("zerow", f"{int(zero.sum())} vertices have no skin weight; bound to joint "
                               f"{self.skeleton.names[0]!r}")
            W[zero, 0], J[zero, 0] = 1.0, 0
            s = W.sum(axis=1)
        if np.abs(s - 1).max() > 1e-3:
            self.warn("unnorm", f"{int((np.abs(s - 1) > 1e-3).sum())} vertices have skin weights not summing "
                                f"to 1 (range {s.min():.3g}..{s.max():.3g}); renormalized")
        W /= s[:, None]
        keep = max(int((W > 0).sum(axis=1).max()), 1)
        return Skin(J[:, :keep].copy(), W[:, :keep].copy())

    # -- materials ------------------------------------------------------------------------------
    def _materials(self):
        doc = self.doc
        out = Materials()
        tex_map: dict[int, int] = {}
        img_map: dict[int, int] = {}
        smp_map: dict[int, int] = {}
        ext: set[str] = set()
        used = sorted(self.mat_map.items(), key=lambda kv: kv[1])
        for src, _ in used:
            mat = copy.deepcopy(doc.array("materials")[src])
            where = f"materials[{src}]"
            for info, ptr in _texture_infos(mat, where):
                t = info.get("index")
                tex = doc.get("textures", t, f"{ptr}.index")
                if t not in tex_map:
                    tex_map[t] = len(out.textures)
                    tcopy = copy.deepcopy(tex)
                    if "sampler" in tcopy:
                        doc.get("samplers", tcopy["sampler"], f"textures[{t}].sampler")
                        s = tcopy["sampler"]
                        if s not in smp_map:
                            smp_map[s] = len(out.samplers)
                            out.samplers.append(copy.deepcopy(doc.array("samplers")[s]))
                        tcopy["sampler"] = smp_map[s]
                    if "source" in tcopy:
                        i = tcopy["source"]
                        doc.get("images", i, f"textures[{t}].source")
                        if i not in img_map:
                            img_map[i] = len(out.images)
                            out.images.append(self._image(i))
                        tcopy["source"] = img_map[i]
                    ext.update(_extension_names(tcopy))
                    out.textures.append(tcopy)
                info["index"] = tex_map[t]
            ext.update(_extension_names(mat))
            out.materials.append(mat)
        out.extensions = sorted(ext)
        self.materials_out = out

    def _image(self, i: int) -> Image:
        doc = self.doc
        img = doc.array("images")[i]
        where = f"images[{i}]"
        mime = doc.string(img, where, "mimeType")
        if "bufferView" in img:
            data, _ = doc.buffer_view(img["bufferView"], f"{where}.bufferView")
            data = bytes(data)
        elif "uri" in img:
            data = resolve_uri(doc, doc.base, f"{where}.uri", doc.string(img, where, "uri"), None)
        else:
            raise doc.error(where, "needs a uri or a bufferView")
        if mime is None:
            mime = "image/png" if data[:4] == b"\x89PNG" else "image/jpeg" if data[:2] == b"\xff\xd8" else None
        if mime not in ("image/png", "image/jpeg"):
            self.warn(f"mime{i}", f"{where} has MIME type {mime!r}; carried through as is")
        return Image(data, mime or "application/octet-stream", img.get("name") if isinstance(img.get("name"), str) else None)

    # -- animations -----------------------------------------------------------------------------
    def _clips(self) -> list[Clip]:
        doc = self.doc
        clips, names = [], set()
        mesh_of_node = self.morph_offsets
        for a, anim in enumerate(doc.array("animations")):
            where = f"animations[{a}]"
            samplers = anim.get("samplers", [])
            if not isinstance(samplers, list):
                raise doc.error(f"{where}.samplers", "must be an array")
            cache: dict[int, tuple] = {}
            tracks, morph, seen = [], [], set()
            for c, ch in enumerate(anim.get("channels", [])):
                cw = f"{where}.channels[{c}]"
                if not isinstance(ch, dict):
                    raise doc.error(cw, "must be an object")
                s = ch.get("sampler")
                if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s < len(samplers):
                    raise doc.error(f"{cw}.sampler", f"index {s!r} is not in {where}.samplers (which has {len(samplers)})")
                target = ch["target"]
                path = target.get("path")
                if path not in ("translation", "rotation", "scale", "weights"):
                    if isinstance(path, str):
                        self.warn(f"path{path}", f"{cw}.target.path {path!r} is not supported; ignored")
                        continue
                    raise doc.error(f"{cw}.target.path", "must be a string")
                if "node" not in target:
                    continue
                node = target["node"]
                doc.get("nodes", node, f"{cw}.target.node")
                if (node, path) in seen:
                    self.warn("dupchannel", f"{cw} animates a node property already animated; ignored")
                    continue
                seen.add((node, path))
                if path == "weights":
                    if node not in mesh_of_node:
                        continue
                    base, nt = mesh_of_node[node]
                    times, values, interp = self._sampler(samplers[s], f"{where}.samplers[{s}]", cache, s, nt)
                    morph.append(MorphTrack(np.arange(base, base + nt), times, values, interp))
                    continue
                if node not in self.jindex:
                    self.warn("nonjoint", f"{cw}: channels on nodes outside the skeleton are ignored")
                    continue
                width = 4 if path == "rotation" else 3
                times, values, interp = self._sampler(samplers[s], f"{where}.samplers[{s}]", cache, s, width,
                                                      rotation=path == "rotation")
                k = self.jindex[node]
                if k in self.fold_trs:
                    values = _fold_track(values, path, *self.fold_trs[k], interp)
                tracks.append(Track(k, path, times, values, interp))
            if not tracks and not morph:
                self.warn(f"empty{a}", f"{where} animates nothing in the skeleton; dropped")
                continue
            name = anim.get("name") if isinstance(anim.get("name"), str) and anim.get("name") else f"clip{a}"
            base, m = name, 1
            while name in names:
                name = f"{base}.{m:03d}"
                m += 1
            names.add(name)
            clips.append(Clip(name, tracks, morph))
        return clips

    def _sampler(self, smp, where: str, cache: dict, s: int, width: int, rotation: bool = False):
        doc = self.doc
        if not isinstance(smp, dict):
            raise doc.error(where, "must be an object")
        key = (s, width)
        if key in cache:
            return cache[key]
        interp = smp.get("interpolation", "LINEAR")
        if interp not in ("LINEAR", "STEP", "CUBICSPLINE"):
            raise doc.error(f"{where}.interpolation", f"{interp!r} is not LINEAR, STEP or CUBICSPLINE")
        times = read_accessor(doc, smp.get("input"), f"{where}.input", ("SCALAR",), FLOAT)[:, 0]
        if (times < 0).any():
            raise doc.error(f"{where}.input", "keyframe times must not be negative")
        if times.size > 1 and (np.diff(times) <= 0).any():
            raise doc.error(f"{where}.input", "keyframe times must be strictly increasing")
        out = read_accessor(doc, smp.get("output"), f"{where}.output", ("SCALAR", "VEC3", "VEC4"), FLOAT, SNORM)
        k = times.size
        per = 3 if interp == "CUBICSPLINE" else 1
        flat = out.reshape(-1)
        if flat.size != k * per * width:
            raise doc.error(f"{where}.output", f"has {flat.size} values; {k} keys of {interp} need {k * per * width}")
        values = flat.reshape(k, per, width) if per == 3 else flat.reshape(k, width)
        if rotation:
            n = np.linalg.norm(values[:, 1] if per == 3 else values, axis=-1)
            if (n < 1e-6).any():
                raise doc.error(f"{where}.output", "contains a zero rotation quaternion")
            if per == 3:
                values = values.copy()
                values[:, 1] /= n[:, None]
            else:
                values = values / n[:, None]
        cache[key] = (times, values, interp)
        return cache[key]


def _invertible(m: np.ndarray) -> bool:
    a = m[:3, :3]
    scale = np.abs(a).max()
    return bool(scale > 0 and abs(np.linalg.det(a)) > 1e-12 * scale ** 3)


def _check_finite(doc: Document, model: Model):
    """Finite inputs can still overflow once combined (huge scales times huge offsets)."""
    mesh, sk = model.mesh, model.skeleton
    arrays = [("mesh positions", mesh.positions), ("joint transforms", sk.translations),
              ("joint transforms", sk.scales), ("bind matrices", sk.bind_matrices)]
    arrays += [("normals", mesh.normals)] if mesh.normals is not None else []
    arrays += [("morph targets", t.positions) for t in mesh.morph_targets]
    arrays += [(f"animation {c.name!r}", t.values) for c in model.clips for t in c.tracks]
    for what, a in arrays:
        if not np.isfinite(a).all():
            raise GltfError(doc.path, "", f"{what} overflow when combined with the node transforms")
    if not np.isfinite(invert_affine(sk.bind_matrices)).all():
        raise GltfError(doc.path, "", "bind matrices overflow when inverted")


def _fold_track(values, path, matrix, rot, scale, interp):
    """Re-express a root joint's track under a folded static similarity ``matrix``."""
    lin = matrix[:3, :3]
    v = np.array(values, dtype=np.float64)
    if path == "translation":
        if interp == "CUBICSPLINE":
            v = v @ lin.T
            v[:, 1] += matrix[:3, 3]
        else:
            v = v @ lin.T + matrix[:3, 3]
    elif path == "rotation":
        v = quat_mul(np.broadcast_to(rot, v.shape), v)
    else:
        v = v * scale
    return v


def _triangulate(doc: Document, idx: np.ndarray, mode: int, where: str) -> np.ndarray:
    if mode == 4:
        if idx.size % 3:
            raise doc.error(f"{where}.indices", f"{idx.size} indices do not make whole triangles")
        f = idx.reshape(-1, 3)
    elif mode == 5:   # strip: alternate winding
        if idx.size < 3:
            raise doc.error(where, "a triangle strip needs at least 3 indices")
        i = np.arange(idx.size - 2)
        f = np.stack([idx[i], idx[i + 1 + (i % 2)], idx[i + 2 - (i % 2)]], axis=1)
    else:             # fan
        if idx.size < 3:
            raise doc.error(where, "a triangle fan needs at least 3 indices")
        i = np.arange(1, idx.size - 1)
        f = np.stack([np.full(i.size, idx[0]), idx[i], idx[i + 1]], axis=1)
    degenerate = (f[:, 0] == f[:, 1]) | (f[:, 1] == f[:, 2]) | (f[:, 0] == f[:, 2])
    return f[~degenerate].astype(np.int64)


def _weld(part: dict) -> dict:
    """Merge vertices of a non-indexed primitive whose every attribute is identical."""
    cols = [part["pos"], part["joints"].astype(np.float64), part["weights"]]
    cols += [x for x in (part["nrm"],) if x is not None] + part["uvs"] + part["colors"]
    cols += [d for dp, dn in part["deltas"] for d in (dp, dn) if d is not None]
    key = np.ascontiguousarray(np.hstack(cols))
    _, first, inverse = np.unique(key.view(np.dtype((np.void, key.dtype.itemsize * key.shape[1]))),
                                  return_index=True, return_inverse=True)
    # Keep vertices in first-occurrence order so the result does not depend on sorting.
    order = np.argsort(first, kind="stable")
    rank = np.empty_like(order)
    rank[order] = np.arange(order.size)
    keep = first[order]
    remap = rank[inverse.reshape(-1)]
    out = dict(part)
    for name in ("pos", "nrm", "joints", "weights"):
        if out[name] is not None:
            out[name] = out[name][keep]
    out["uvs"] = [u[keep] for u in part["uvs"]]
    out["colors"] = [c[keep] for c in part["colors"]]
    out["deltas"] = [(dp[keep], None if dn is None else dn[keep]) for dp, dn in part["deltas"]]
    out["faces"] = [(remap[f], m) for f, m in part["faces"]]
    return out



def _texture_infos(obj, pointer: str):
    """Every textureInfo object (a ``*Texture`` field holding ``index``) inside a material."""
    stack = [(obj, pointer)]
    while stack:
        o, p = stack.pop()
        if isinstance(o, dict):
            for k, v in o.items():
                if k.endswith("Texture") and isinstance(v, dict) and "index" in v:
                    yield v, f"{p}.{k}"
                elif isinstance(v, (dict, list)):
                    stack.append((v, f"{p}.{k}"))
        elif isinstance(o, list):
            stack.extend((v, f"{p}[{i}]") for i, v in enumerate(o))


def _extension_names(obj) -> set[str]:
    out, stack = set(), [obj]
    while stack:
        o = stack.pop()
        if isinstance(o, dict):
            if isinstance(o.get("extensions"), dict):
                out.update(k for k in o["extensions"] if isinstance(k, str))
            stack.extend(o.values())
        elif isinstance(o, list):
            stack.extend(o)
    return out
