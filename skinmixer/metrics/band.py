"""How narrow the junction is: the seam band of issue 14, measured on the output.

The cut of each input is where its presence (recomputed from the inputs, before the
fusion narrows it) crosses 1/2, and where its kept part enters another input's kept part
(the 1/2 level of that part's winding number along its edges). The figures:

* ``junction_band_edges``: distance to the nearest cut point, in the local edge length
  there (p95, max), of the junction vertices that lie on an input's surface (within half
  a local edge length): the input surface the junction took over. Junction vertices off
  every input (a cap over a removed limb, a bridge across a gap) are new surface where the
  inputs had none, and are not counted;
* ``kept_far_faces`` / ``kept_far_verbatim``: the faces of the inputs' kept sides (scraps
  cut off from their part aside) farther
  than ``junction_width + 1`` local edge lengths from every cut, outside every other kept
  part, and how many of them the output holds verbatim.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import native
from ..geometry.boxes import faces_reaching, used_box
from ..fusion.presence import model_presence
from ..fusion.preserve import drop_stubs
from ..geometry.edges import unique_ids
from ..geometry.isoline import isoline_points, vertex_edge_length
from ..model import Model

NEAREST = 32
BLOCK = 32768     # points asked at once


@dataclass
class Cut:
    """The inputs' cut points ``points`` (k, 3) with the local edge length ``scale`` (k,)
    there, per input its kept faces ``kept`` (F_i,) bool, and ``trees``: per input the
    winding number of its kept faces (:func:`~skinmixer.geometry.native.winding_tree`),
    where it was asked."""

    points: np.ndarray
    scale: np.ndarray
    kept: list[np.ndarray]
    trees: dict = dataclasses.field(default_factory=dict)
    _tree: object = None             # the cut points' k-d tree, built when first asked

    def tree(self) -> cKDTree:
        """The cut points' k-d tree, built once."""
        if self._tree is None:
            self._tree = cKDTree(self.points)
        return self._tree

    def edges_away(self, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """(q,) distance of each point of Q (q, 3) to the cut in local edge lengths: the
        smallest ratio over its ``NEAREST`` nearest cut points (the inputs' edge lengths
        differ, so the nearest point is not always the one in whose band Q lies); and (q,)
        that point's edge length."""
        k = min(NEAREST, len(self.points))
        r_out, s_out = np.empty(len(Q)), np.empty(len(Q))
        # In blocks: k distances and indices a point are 0.5 KB, and a dense body asks
        # hundreds of thousands of points (issue 17's memory bound).
        for a in range(0, len(Q), BLOCK):
            d, i = self.tree().query(Q[a:a + BLOCK], k=k)
            d, i = d.reshape(-1, k), i.reshape(-1, k)
            r = d / np.maximum(self.scale[i], 1e-12)
            best = np.argmin(r, axis=1)
            rows = np.arange(len(r))
            r_out[a:a + BLOCK], s_out[a:a + BLOCK] = r[rows, best], self.scale[i[rows, best]]
        return r_out, s_out


    def farther_than(self, Q: np.ndarray, edges: float) -> np.ndarray:
        """(q,) bool: is each point of Q (q, 3) more than ``edges`` local edge lengths from
        the cut (:meth:`edges_away` > ``edges``)? The same answer at a fraction of the cost
        on a dense mesh: the nearest cut point over the largest edge length bounds every
        ratio from below, so only the points that bound does not settle are asked in full."""
        smax = max(float(self.scale.max()), 1e-12)
        # The distance to the cut points' box bounds the distance to each of them: most of
        # a dense body is settled by that alone, the rest by the nearest cut point.
        lo, hi = self.points.min(axis=0), self.points.max(axis=0)
        out = np.linalg.norm(np.maximum(np.maximum(lo - Q, Q - hi), 0.0), axis=1) / smax > edges
        near = np.nonzero(~out)[0]
        if len(near):
            d1, _ = self.tree().query(Q[near], k=1)
            out[near] = d1 / smax > edges
        ask = np.nonzero(~out)[0]
        if len(ask):
            out[ask] = self.edges_away(Q[ask])[0] > edges
        return out


def input_cut(plan, names: list[str], bases: dict | None = None) -> Cut | None:
    """The cut of the inputs ``names`` of a plan (None where there is none); ``bases``: the
    fusion's {name: :class:`~skinmixer.fusion.presence.PresenceBase`}, where known."""
    params = dataclasses.replace(plan.recipe.fusion, junction_width=0.0)
    pres, kept = [], []
    for n in names:
        p = model_presence(plan.models[n], plan.geometry[n], None, params, (bases or {}).get(n))
        pres.append(p)
        side = np.where(p.decided >= 0, p.decided == 1, (p.face_presence() >= 0.5).all(axis=1))
        # A scrap cut off from its part (a hoof weighted to an IK joint the remove keeps) is
        # not the kept side: the fusion drops it too.
        kept.append(drop_stubs(side & (p.decided < 0), p, params.stub) | (p.decided == 1))
    pts, scale, trees = [], [], {}
    for i, (n, p) in enumerate(zip(names, pres)):
        V = plan.models[n].mesh.positions
        here = [isoline_points(V, p.tris[p.decided < 0], p.presence)]
        for j, m in enumerate(names):
            if j != i and kept[j].any() and kept[i].any():
                # Outside the other kept part's box its winding number stays under 1/2 (see
                # seam_band): only faces with a corner in the box can cross the level, and
                # only their corners are asked.
                OV, OT = plan.models[m].mesh.positions, pres[j].tris[kept[j]]
                lo, hi = used_box(OV, OT)
                T = p.tris[kept[i]]
                inbox = ((V >= lo) & (V <= hi)).all(axis=1)
                used = unique_ids(T[inbox[T].any(axis=1)])
                w = np.zeros(len(V))
                if len(used):
                    if j not in trees:
                        trees[j] = native.winding_tree(OV, OT)
                    w[used] = trees[j](V[used])
                here.append(isoline_points(V, T, w))
        here = np.vstack(here)
        if len(here):
            used = unique_ids(p.tris)
            _, k = cKDTree(V[used]).query(here)
            pts.append(here)
            scale.append(vertex_edge_length(V, p.tris, at=used[k])[used[k]])
    if not pts:
        return None
    return Cut(np.vstack(pts), np.concatenate(scale), kept, trees)


def junction_reach(plan, names: list[str], cut: Cut, Q: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(q,) distance of the points Q (q, 3) to the cut in local edge lengths, and (q,) bool
    whether each lies on an input's surface (within half that length)."""
    r, length = cut.edges_away(Q)
    on = np.zeros(len(Q), dtype=bool)
    if not len(Q):
        return r, on
    # Only faces within reach of the points' box can be within half an edge of one of them.
    reach = 0.5 * float(length.max())
    lo, hi = Q.min(axis=0) - reach, Q.max(axis=0) + reach
    for n in names:
        m = plan.models[n].mesh
        T = m.triangles[faces_reaching(m.positions, m.triangles, lo, hi)]
        if len(T):
            d2, _, _ = native.point_mesh_squared_distance(Q, m.positions, T)
            on |= np.sqrt(d2) <= 0.5 * length
    return r, on


def seam_band(plan, model: Model, junction: np.ndarray, provenance: tuple[np.ndarray, np.ndarray],
              names: list[str], bases: dict | None = None) -> dict:
    """The band figures of the output ``model`` whose ``junction`` (F,) bool faces the
    fusion made; ``provenance`` is :func:`~.mesh.face_provenance` over the inputs ``names``;
    ``bases`` as for :func:`input_cut`."""
    width = plan.recipe.fusion.junction_width
    cut = input_cut(plan, names, bases)
    out = {"junction_width": width, "junction_band_edges": None, "kept_far_faces": 0, "kept_far_verbatim": 0}
    if cut is None:
        return out
    jv = unique_ids(model.mesh.triangles[junction])
    if len(jv):
        r, on = junction_reach(plan, names, cut, model.mesh.positions[jv])
        if on.any():
            out["junction_band_edges"] = {"p95": float(np.percentile(r[on], 95)), "max": float(r[on].max())}
    face_model, face_source = provenance
    for i, n in enumerate(names):
        m = plan.models[n].mesh
        idx = np.nonzero(cut.kept[i])[0]
        c = None                      # the kept faces' centroids, where another part is asked
        # Each vertex once (a vertex is the corner of about six faces), then per corner.
        verts, at = np.unique(m.triangles[idx], return_inverse=True)
        far = cut.farther_than(m.positions[verts], width + 1)[at.reshape(-1, 3)].all(axis=1)
        for j, o in enumerate(names):
            if j != i and cut.kept[j].any():
                om = plan.models[o].mesh
                T = om.triangles[cut.kept[j]]
                # Outside the other's bounding box means outside its convex hull, where a
                # surface's winding number stays under 1/2: only the points in the box are asked.
                lo, hi = used_box(om.positions, T)
                if c is None:
                    t = m.triangles[idx]
                    c = (m.positions[t[:, 0]] + m.positions[t[:, 1]] + m.positions[t[:, 2]]) / 3.0
                ask = np.nonzero(far & ((c >= lo) & (c <= hi)).all(axis=1))[0]
                if len(ask):
                    # The same kept faces as the cut's (welded corners: the same positions).
                    if j not in cut.trees:
                        cut.trees[j] = native.winding_tree(om.positions, T)
                    far[ask] &= cut.trees[j](c[ask]) < 0.5
        out["kept_far_faces"] += int(far.sum())
        verbatim = np.zeros(len(m.triangles), dtype=bool)
        verbatim[face_source[face_model == i]] = True
        out["kept_far_verbatim"] += int(verbatim[idx[far]].sum())
    return out
