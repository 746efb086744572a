"""The report's ``mesh`` section, measured on the output mesh itself (contract 3).

Nothing here is taken from the fusion stage's bookkeeping: junction faces are the faces of
the material tagged ``extras.skinmixer = "junction"``; which input a preserved face comes
from is found by matching its corners, exactly (in float32, as written), against the input
faces, so a face that is not verbatim is not counted as preserved; topology is taken after
welding vertices by position; quads are the consecutive junction triangle pairs the writer
keeps together. The tests compare these figures with what the stage says it did.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..geometry.components import contact_bodies, face_components
from ..geometry.edges import (edge_counts, edge_keys, face_edges, face_pairs, sorted_member, unique_ids,
                              weld_by_position)
from ..geometry.loops import border_loops
from ..geometry.quality import dihedral_angles, folded_edges, min_angles
from ..geometry.sizing import border_sizing
from ..model import Mesh, Model
from ..options import FusionParams


def junction_faces(model: Model) -> np.ndarray:
    """(F,) bool faces whose material is the mix's junction material."""
    tagged = [i for i, m in enumerate(model.materials.materials) if isinstance(m.get("extras"), dict) and m["extras"].get("skinmixer") == "junction"]
    return np.isin(model.mesh.face_material, tagged)


def _face_keys(V: np.ndarray, F: np.ndarray) -> np.ndarray:
    """(F,) one opaque key per face: its three corners in order, in float32."""
    return np.ascontiguousarray(V.astype(np.float32)[F].reshape(len(F), 9)).view(np.dtype((np.void, 36))).ravel()


def face_provenance(V: np.ndarray, F: np.ndarray, inputs: list[Mesh]) -> tuple[np.ndarray, np.ndarray]:
    """(F,) input index and (F,) source face of every face of (V, F) equal to an input face
    corner for corner (in float32), -1 where none is: the verbatim preserved faces (of
    identical input faces, the first).

    Faces are matched by a 64-bit hash of their key, sorted as integers (a sort of 36-byte
    keys compares them byte by byte: 1.7 s at 900k faces), and every match is confirmed on
    the whole key; where an output face's hash leads to another key (a collision, never
    seen), the input is searched on the whole keys as before."""
    keys = _face_keys(V, F)
    hashes = _hash(keys)
    model = -np.ones(len(F), dtype=np.int64)
    source = -np.ones(len(F), dtype=np.int64)
    for i, m in enumerate(inputs):
        if not m.n_faces or not len(F):
            continue
        k = _face_keys(m.positions, m.triangles)
        kh = _hash(k)
        order = np.argsort(kh, kind="stable")
        sh = kh[order]
        pos = np.minimum(np.searchsorted(sh, hashes), len(k) - 1)
        same_hash = sh[pos] == hashes
        match = same_hash & (k[order][pos] == keys)
        if (same_hash & ~match).any():
            # A face whose hash's first input face is another key: the exact search.
            exact = np.argsort(k, kind="stable")
            epos = np.minimum(np.searchsorted(k[exact], keys), len(k) - 1)
            hit = (k[exact][epos] == keys) & (model < 0)
            model[hit] = i
            source[hit] = exact[epos[hit]]
            continue
        hit = match & (model < 0)
        model[hit] = i
        source[hit] = order[pos[hit]]
    return model, source


def _hash(keys: np.ndarray) -> np.ndarray:
    """(n,) uint64 hash of 36-byte face keys (their nine 32-bit words, mixed)."""
    w = np.ascontiguousarray(keys).view(np.uint32).reshape(len(keys), 9).astype(np.uint64)
    h = np.full(len(keys), np.uint64(0xCBF29CE484222325))
    with np.errstate(over="ignore"):
        for j in range(9):
            h = (h ^ w[:, j]) * np.uint64(0x100000001B3)
            h ^= h >> np.uint64(29)
    return h


def _edge_keys(P: np.ndarray, edges: np.ndarray) -> np.ndarray:
    """(E,) one opaque key per undirected edge (E, 2): its end positions in float32, the
    lexicographically smaller first, so that edges compare across meshes."""
    P = P.astype(np.float32)
    a, b = P[edges[:, 0]], P[edges[:, 1]]
    differ = a != b
    first = np.argmax(differ, axis=1)
    rows = np.arange(len(edges))
    a_first = (a[rows, first] < b[rows, first])[:, None]
    pair = np.concatenate([np.where(a_first, a, b), np.where(a_first, b, a)], axis=1)
    return np.ascontiguousarray(pair).view(np.dtype((np.void, 24))).ravel()


@dataclass
class InputTopology:
    """What the report needs of one input's own topology, after welding it by position
    (:func:`input_topology`; it depends on the input alone, so it can be found early).

    Attributes
    ----------
    tris : (F, 3) welded triangles; edges : (E,) int64 sorted keys of its edges (a * n + b,
    a < b); non_manifold : edges with more than two faces; border : (B,) position keys
    (:func:`_edge_keys`) of its border edges; loops : its border loops (vertex arrays)
    """

    tris: np.ndarray
    edges: np.ndarray
    non_manifold: int
    border: np.ndarray
    loops: list


def input_topology(mesh: Mesh) -> InputTopology:
    """The :class:`InputTopology` of an input mesh."""
    n = len(mesh.positions)
    tris = weld_by_position(mesh.positions)[mesh.triangles]
    e_in, c = edge_counts(tris)
    return InputTopology(tris, e_in[:, 0] * n + e_in[:, 1], int((c > 2).sum()),
                         _edge_keys(mesh.positions, e_in[c == 1]), border_loops(tris))


def _input_topology(inputs: list[Mesh], face_model: np.ndarray, face_source: np.ndarray,
                    known: list[InputTopology] | None = None) -> dict:
    """Non-manifold edges, border loops (and how many survive whole) and border edges of
    the inputs, after welding each by position; ``known``: their :func:`input_topology`,
    when already found."""
    nm, loops_in, surviving, border = 0, 0, 0, []
    for mi, m in enumerate(inputs):
        topo = known[mi] if known is not None else input_topology(m)
        nm += topo.non_manifold
        border.append(topo.border)
        loops_in += len(topo.loops)
        # An input border loop survives when every one of its edges is on a preserved face
        # (edges as int64 keys, sorted: membership by binary search, not sets of tuples).
        n = len(m.positions)
        kept = topo.tris[face_source[face_model == mi]]
        kept_keys = unique_ids(edge_keys(kept, n))
        kept_verts = np.zeros(n, dtype=bool)
        kept_verts[kept.ravel()] = True
        for loop in topo.loops:
            # An open chain (non-manifold input) or a one-vertex pinch has closing "edges"
            # that are no edges: only its real edges must all be kept.
            ring = np.sort(np.stack([loop, np.roll(loop, -1)], axis=1), axis=1)
            real = (ring[:, 0] * n + ring[:, 1])[sorted_member(topo.edges, ring[:, 0] * n + ring[:, 1])]
            surviving += bool(sorted_member(kept_keys, real).all()) if len(real) else bool(kept_verts[loop].any())
    return {"non_manifold": nm, "loops": loops_in, "surviving": surviving,
            "border": np.concatenate(border) if border else np.zeros(0, dtype=np.dtype((np.void, 24)))}


def _junction_quality(V: np.ndarray, T: np.ndarray, junction: np.ndarray, h: float, params: FusionParams,
                      canon: np.ndarray) -> dict:
    """Edge ratio to the local seam edge length, minimum angles, quad pairing, folds and
    the dihedral angle across the seam, of the junction faces; ``canon`` (n,) the mesh's
    :func:`weld_by_position`."""
    jt = V[T[junction]]
    e = np.linalg.norm(jt - np.roll(jt, -1, axis=1), axis=2).ravel()
    mid = (0.5 * (jt + np.roll(jt, -1, axis=1))).reshape(-1, 3)
    ratio = e / border_sizing(V, T[junction], h / params.voxel_factor, params.sizing_floor * h,
                              params.sizing_softening * h)(mid)
    ang = min_angles(jt)
    out = {"junction_edge_ratio": {"p5": float(np.percentile(ratio, 5)), "median": float(np.median(ratio)),
                                   "p95": float(np.percentile(ratio, 95))},
           "junction_min_angle_deg": {"p5": float(np.percentile(ang, 5)), "median": float(np.median(ang))},
           "junction_quad_ratio": 2.0 * _consecutive_pairs(T, np.nonzero(junction)[0]) / int(junction.sum()),
    }
    # Every face on an edge of a junction face shares a (welded) vertex with it: the faces
    # that do are all the edge figures below read (issue 17: not the whole dense mesh).
    mark = np.zeros(len(V), dtype=bool)
    mark[canon[T[junction]].ravel()] = True
    near = mark[canon[T]].any(axis=1)
    T, junction = T[near], junction[near]
    out["junction_folded_edges"] = folded_edges(V, T, junction, params.max_dihedral)
    # How sharply the junction meets the preserved surface: the angle between the two
    # faces on each seam edge (0 = the surface continues smoothly).
    fa, fb = face_pairs(V, T)
    seam = junction[fa] != junction[fb]
    if seam.any():
        d = dihedral_angles(V, T, fa[seam], fb[seam])
        out["seam_dihedral_deg"] = {"median": float(np.median(d)), "p95": float(np.percentile(d, 95))}
    return out


def _consecutive_pairs(T: np.ndarray, idx: np.ndarray) -> int:
    """How many quads: consecutive faces of ``idx`` sharing an edge, taken greedily in order."""
    pairs, k = 0, 0
    while k + 1 < len(idx):
        f0, f1 = idx[k], idx[k + 1]
        if f1 == f0 + 1 and len(set(T[f0].tolist()) & set(T[f1].tolist())) == 2:
            pairs += 1
            k += 2
        else:
            k += 1
    return pairs


def mesh_metrics(V: np.ndarray, T: np.ndarray, junction: np.ndarray, inputs: list[Mesh], names: list[str],
                 h: float, params: FusionParams = FusionParams(), provenance=None, bodies=None,
                 input_topo: list[InputTopology] | None = None) -> dict:
    """The ``mesh`` section of contract 3 for the mesh (V (n, 3), T (m, 3)) whose ``junction``
    (m,) bool faces the fusion made, mixed from ``inputs`` (one Mesh per model ``names``) at
    voxel ``h``; ``provenance`` is :func:`face_provenance` of it and ``bodies`` (m,) its
    :func:`~skinmixer.geometry.components.contact_bodies` at ``h`` and ``input_topo`` the
    inputs' :func:`input_topology`, when already known."""
    canon = weld_by_position(V)
    Tw = canon[T]
    edges, counts = edge_counts(Tw)
    face_model, face_source = provenance if provenance is not None else face_provenance(V, T, inputs)
    face_model = np.where(junction, -1, face_model)
    border = {tuple(e) for e in edges[counts == 1].tolist()}
    je = {tuple(e) for e in face_edges(Tw[junction], sort=True).tolist()}
    topo = _input_topology(inputs, face_model, face_source, input_topo)
    new_border = int((~np.isin(np.unique(_edge_keys(V, edges[counts == 1])), topo["border"])).sum())
    comp = face_components(Tw, len(V))
    # The main body: the largest component holding junction faces; which inputs it joins.
    jcomp = comp[junction]
    main = int(np.bincount(jcomp).argmax()) if len(jcomp) else int(np.bincount(comp).argmax()) if len(comp) else 0
    # Bodies: pieces that touch (within a voxel) count as one, as a segmented input's do.
    body = contact_bodies(V, T, h) if bodies is None else bodies
    main_body = int(np.bincount(body[junction] if junction.any() else body).argmax()) if len(body) else 0

    def joined(label, which):
        return sorted({names[m] for m in unique_ids(face_model[(label == which) & (face_model >= 0)]).tolist()})

    out = {
        "vertices": int(len(V)), "faces": int(len(T)),
        "preserved_faces": int((~junction).sum()), "junction_faces": int(junction.sum()),
        "preserved_faces_verbatim": int((face_model >= 0).sum()),
        "open_seam_edges": len(je & border), "non_manifold_edges_added": max(0, int((counts > 2).sum()) - topo["non_manifold"]),
        "boundary_loops_in": int(topo["loops"]), "boundary_loops_out": len(border_loops(Tw)),
        "boundary_loops_surviving": int(topo["surviving"]), "new_border_edges": int(new_border),
        "components": int(len(unique_ids(comp))), "main_component_models": joined(comp, main),
        "bodies": int(len(unique_ids(body))), "main_body_models": joined(body, main_body),
        "floating_faces": int((body != main_body).sum()) if len(body) else 0,
    }
    if junction.any():
        out.update(_junction_quality(V, T, junction, h, params, canon))
    return out


def model_mesh_metrics(model: Model, inputs: dict[str, Mesh], h: float, params: FusionParams = FusionParams(),
                       provenance=None, bodies=None, input_topo=None) -> dict:
    """:func:`mesh_metrics` of an output model (as written, or read back from its glb)."""
    return mesh_metrics(model.mesh.positions, model.mesh.triangles, junction_faces(model), list(inputs.values()),
                        list(inputs), h, params, provenance, bodies, input_topo)
