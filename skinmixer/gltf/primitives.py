"""One glTF mesh primitive as per-vertex arrays and triangles in the shared bind space.

Every attribute is checked against POSITION's count, influences against the skin's joint
count, indices against the vertex count; strips and fans are triangulated (degenerate
triangles dropped) and a non-indexed primitive is welded where every attribute agrees.
"""

from __future__ import annotations

import numpy as np

from .accessors import FLOAT, I8_I16, NORMALIZABLE_INTS, U8_U16, read_accessor
from .document import Document

MAX_VERTICES = 10_000_000


def read_primitive(doc: Document, prim: dict, where: str, xform: np.ndarray, joint_map, bone,
                   target_base, n_targets: int, mat_map: dict[int, int], warn) -> dict | None:
    """The vertices and faces of primitive ``prim`` (at JSON location ``where``).

    Parameters
    ----------
    xform : (4, 4) mesh space to bind space
    joint_map : (n,) int64 joint of each of the skin's joints, or None for a rigid mesh
    bone : joint index a rigid mesh is bound to (with weight 1), when ``joint_map`` is None
    target_base : index of the mesh's first morph target in the output, or None
    n_targets : the mesh's morph target count (0: its targets are not read)
    mat_map : {document material: output material}, extended with this primitive's
    warn : callable(key, message), logs once per key

    Returns
    -------
    dict of ``pos`` (V, 3), ``nrm`` (V, 3) or None, ``uvs`` / ``colors`` lists of (V, 2) /
    (V, 4), ``joints`` / ``weights`` (V, K), ``deltas`` list of ((V, 3), (V, 3) or None),
    ``target_base``, ``faces`` [((F, 3) int64, material)]; None for points and lines.
    """
    mode = doc.integer(prim, where, "mode", 4, maximum=6)
    if mode < 4:
        warn("mode", f"{where}: point and line primitives are skipped")
        return None
    attrs = prim.get("attributes")
    if not isinstance(attrs, dict) or "POSITION" not in attrs:
        raise doc.error(f"{where}.attributes", "must have POSITION")
    a = f"{where}.attributes"
    pos = read_accessor(doc, attrs["POSITION"], f"{a}.POSITION", ("VEC3",), FLOAT + NORMALIZABLE_INTS,
                        NORMALIZABLE_INTS)
    nv = pos.shape[0]
    if nv > MAX_VERTICES:
        raise doc.error(f"{a}.POSITION", f"{nv} vertices exceed the limit of {MAX_VERTICES}")
    nrm = _attribute(doc, attrs, a, "NORMAL", nv, ("VEC3",), FLOAT, I8_I16)
    uvs, colors, k = [], [], 0
    while f"TEXCOORD_{k}" in attrs:
        uvs.append(_attribute(doc, attrs, a, f"TEXCOORD_{k}", nv, ("VEC2",), FLOAT + NORMALIZABLE_INTS,
                              NORMALIZABLE_INTS))
        k += 1
    k = 0
    while f"COLOR_{k}" in attrs:
        c = _attribute(doc, attrs, a, f"COLOR_{k}", nv, ("VEC3", "VEC4"), FLOAT, U8_U16)
        colors.append(np.hstack([c, np.ones((nv, 1))]) if c.shape[1] == 3 else c)
        k += 1
    if joint_map is not None:
        joints, weights = _influences(doc, attrs, a, nv, joint_map, warn)
    else:
        joints = np.full((nv, 1), bone, dtype=np.int64)
        weights = np.ones((nv, 1))
    deltas = _target_deltas(doc, prim, where, nv) if n_targets else []
    faces = _faces(doc, prim, where, nv, mode)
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
        material = mat_map.setdefault(prim["material"], len(mat_map))
    part = dict(pos=pos, nrm=nrm, uvs=uvs, colors=colors, joints=joints, weights=weights,
                deltas=deltas, target_base=target_base, faces=[(faces, material)])
    if "indices" not in prim:
        part = _weld(part)
    return part


def _attribute(doc: Document, attrs: dict, a: str, name: str, nv: int, types, comps, norm, finite: bool = True):
    """(nv, C) float64 attribute ``name`` (None where absent) of the attributes at ``a``
    (NaN and infinities an error, unless not ``finite``)."""
    if name not in attrs:
        return None
    arr = read_accessor(doc, attrs[name], f"{a}.{name}", types, comps, norm, finite=finite)
    if arr.shape[0] != nv:
        raise doc.error(f"{a}.{name}", f"has {arr.shape[0]} elements but POSITION has {nv}")
    return arr


def _influences(doc: Document, attrs: dict, a: str, nv: int, joint_map: np.ndarray, warn):
    """(nv, 4 n) output joints and weights of every ``JOINTS_n`` / ``WEIGHTS_n`` set;
    negative, NaN and infinite weights become 0, the joint of a zero weight is 0."""
    if "JOINTS_0" not in attrs or "WEIGHTS_0" not in attrs:
        raise doc.error(a, "a skinned primitive needs JOINTS_0 and WEIGHTS_0")
    js, ws, k = [], [], 0
    while f"JOINTS_{k}" in attrs or f"WEIGHTS_{k}" in attrs:
        if f"JOINTS_{k}" not in attrs or f"WEIGHTS_{k}" not in attrs:
            raise doc.error(a, f"JOINTS_{k} and WEIGHTS_{k} must come together")
        jj = read_accessor(doc, attrs[f"JOINTS_{k}"], f"{a}.JOINTS_{k}", ("VEC4",), U8_U16, as_float=False)
        # NaN weights are read as 0, with a warning (Quaternius' Wasp has three vertices of
        # them; Blender and three.js load it): a vertex left with none is bound as below.
        ww = _attribute(doc, attrs, a, f"WEIGHTS_{k}", nv, ("VEC4",), FLOAT, U8_U16, finite=False)
        if jj.shape[0] != nv:
            raise doc.error(f"{a}.JOINTS_{k}", f"has {jj.shape[0]} elements but POSITION has {nv}")
        js.append(jj)
        ws.append(ww)
        k += 1
    joints, weights = np.hstack(js), np.hstack(ws)
    bad = ~np.isfinite(weights)
    if bad.any():
        warn("nanw", f"{int(bad.any(axis=1).sum())} vertices have NaN or infinite skin weights; read as 0")
        weights = np.where(bad, 0.0, weights)
    if (weights < 0).any():
        warn("negw", "negative skin weights set to 0")
        weights = np.maximum(weights, 0.0)
    oob = (joints >= len(joint_map)) & (weights > 0)
    if oob.any():
        v = int(np.argwhere(oob)[0][0])
        raise doc.error(f"{a}.JOINTS_0", f"vertex {v} uses joint {int(joints[oob][0])} but the skin has {len(joint_map)}")
    joints = np.where(weights > 0, joints, 0)
    return joint_map[np.minimum(joints, len(joint_map) - 1)], weights


def _target_deltas(doc: Document, prim: dict, where: str, nv: int) -> list[tuple]:
    """(position (nv, 3), normal (nv, 3) or None) deltas of each of the primitive's targets."""
    deltas = []
    for t, tgt in enumerate(prim.get("targets", [])):
        tw = f"{where}.targets[{t}]"
        if not isinstance(tgt, dict):
            raise doc.error(tw, "must be an object")
        dp = np.zeros((nv, 3))
        dn = None
        if "POSITION" in tgt:
            dp = read_accessor(doc, tgt["POSITION"], f"{tw}.POSITION", ("VEC3",), FLOAT, I8_I16)
        if "NORMAL" in tgt:
            dn = read_accessor(doc, tgt["NORMAL"], f"{tw}.NORMAL", ("VEC3",), FLOAT, I8_I16)
        for arr, name in ((dp, "POSITION"), (dn, "NORMAL")):
            if arr is not None and arr.shape[0] != nv:
                raise doc.error(f"{tw}.{name}", f"has {arr.shape[0]} elements but POSITION has {nv}")
        deltas.append((dp, dn))
    return deltas


def _faces(doc: Document, prim: dict, where: str, nv: int, mode: int) -> np.ndarray:
    """(F, 3) int64 triangles of the primitive's indices (0 .. nv-1 where it has none)."""
    if "indices" in prim:
        idx = read_accessor(doc, prim["indices"], f"{where}.indices", ("SCALAR",), (5121, 5123, 5125),
                            as_float=False)[:, 0]
        if idx.max() >= nv:
            raise doc.error(f"{where}.indices", f"index {int(idx.max())} is not below the vertex count {nv}")
    else:
        idx = np.arange(nv, dtype=np.int64)
    return _triangulate(doc, idx, mode, where)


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
