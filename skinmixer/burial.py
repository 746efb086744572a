"""The cost of candidate frames that bury a completed part in the rest of the body (issue 16's
self-intersection penalty in the frame selection; the paper's suggestion for its second open
limit, section 10.1).

A completed part plays frames of its own model's clips, chosen for their pose: a wolf's tail
swung down in its gallop sinks into a beetle robot's body it was grafted on, a mech's arms
hang through a wolf's back. Before the keyframes are chosen, each candidate frame's pose of
the part is tried against the rest of the output at rest: a few hundred of the part's faces
(spread over it, the ones near the junction left out) are posed with the candidate frame's
rotations on the part's joints and everything else at rest, and the share of their area
newly inside the other inputs' faces (by the generalized winding number, against an
occupancy grid of the rest pose built once) is the frame's cost. The driver is taken at rest
because a cost per (driver frame, candidate frame) pair would cost their product; a part's
own motion is what buries it in a body that holds still around its graft (a tail, a torso
on a quadruped), and the report's ``self_intersection`` measures the real clip.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .geometry import native
from .geometry.edges import unique_ids
from .model import Model, Skin
from .skinning import lbs_many, tree_products, with_ancestors
from .transforms import trs_to_matrix

QUERY = 300          # faces of a part tried per candidate frame, at most
GRID = 40            # occupancy cells across the output's diagonal
NEAR_JUNCTION = 2.0  # faces this many junction edge lengths from the junction are not tried
BATCH = 256          # candidate frames posed at once


class RestBody:
    """The output at rest, for :meth:`cost`: per input model, its faces' sample and the
    occupancy of every other input's faces, found once per mix.

    Parameters
    ----------
    model : the output model (mesh, skin and skeleton; its clips are not used)
    face_model : (F,) input model index of each output face, -1 on the junction
    names : the input models' names, in ``face_model``'s order
    """

    def __init__(self, model: Model, face_model: np.ndarray, names: list[str]):
        V, T = model.mesh.positions, model.mesh.triangles
        self.model, self.names = model, list(names)
        self.parts: dict[str, tuple] = {}
        labels = [int(m) for m in unique_ids(face_model) if m >= 0]
        if len(labels) < 2:
            return
        lo, hi = V.min(axis=0), V.max(axis=0)
        self.cell = float(np.linalg.norm(hi - lo)) / GRID or 1.0
        self.lo = lo - self.cell
        self.shape = np.ceil((hi - lo) / self.cell).astype(np.int64) + 3
        area = 0.5 * np.linalg.norm(np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]]), axis=1)
        junction = face_model < 0
        far = np.ones(len(T), dtype=bool)
        if junction.any():
            jt = V[T[junction]]
            edge = float(np.linalg.norm(jt - np.roll(jt, -1, axis=1), axis=2).mean())
            d, _ = cKDTree(V[unique_ids(T[junction])]).query(V[T].mean(axis=1), workers=-1)
            far = d > NEAR_JUNCTION * edge
        grid = self._grid_points()
        for m in labels:
            faces = np.nonzero((face_model == m) & far & (area > 0))[0]
            others = T[(face_model >= 0) & (face_model != m)]
            if not len(faces) or not len(others):
                continue
            faces = faces[::-(-len(faces) // QUERY)]
            inside = native.fast_winding_number(V, others, grid).reshape(tuple(self.shape)) > 0.5
            corners = T[faces]
            self.parts[self.names[m]] = (corners, area[faces], inside, self._inside(inside, V[corners].mean(axis=1)))

    def _grid_points(self) -> np.ndarray:
        axes = [self.lo[i] + self.cell * np.arange(self.shape[i]) for i in range(3)]
        return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, 3)

    def _inside(self, occupancy: np.ndarray, points: np.ndarray) -> np.ndarray:
        """(..., ) bool: points (..., 3) in an occupied cell (its nearest grid point's)."""
        ijk = np.rint((points - self.lo) / self.cell).astype(np.int64)
        ok = ((ijk >= 0) & (ijk < self.shape)).all(axis=-1)
        ijk = np.clip(ijk, 0, self.shape - 1)
        return ok & occupancy[ijk[..., 0], ijk[..., 1], ijk[..., 2]]

    def cost(self, model_name: str, joints: np.ndarray, rotations: np.ndarray) -> np.ndarray | None:
        """(C,) the share of the part's sampled area newly inside the rest of the body (what
        is inside at rest left out), for C candidate poses of the part: ``rotations`` (C, n, 4)
        local rotations of the output ``joints`` (n,), every other joint at rest. None where
        the model has no part to try."""
        if model_name not in self.parts:
            return None
        corners, area, occupancy, rest = self.parts[model_name]
        sk, skin = self.model.skeleton, self.model.skin
        verts = unique_ids(corners)
        where = np.searchsorted(verts, corners)
        # Forward kinematics of the joints these vertices use and their ancestors only.
        sub, at, parents = with_ancestors(sk.parents, unique_ids(skin.joints[verts][skin.weights[verts] > 0]))
        moved = np.isin(joints, sub)
        local_skin = Skin(at[skin.joints[verts]].clip(0), np.where(at[skin.joints[verts]] >= 0, skin.weights[verts], 0.0))
        inv_bind = np.linalg.inv(sk.bind_matrices[sub])
        total = float(area.sum()) or 1.0
        out = np.zeros(len(rotations))
        for s in range(0, len(rotations), BATCH):
            R = np.broadcast_to(sk.rotations[sub], (len(rotations[s:s + BATCH]), len(sub), 4)).copy()
            R[:, at[joints[moved]]] = rotations[s:s + BATCH][:, moved]
            n = len(R)
            L = trs_to_matrix(np.broadcast_to(sk.translations[sub], (n, len(sub), 3)), R,
                              np.broadcast_to(sk.scales[sub], (n, len(sub), 3)))
            G = tree_products(parents, L, np.matmul, item_dims=2)
            P = lbs_many(self.model.mesh.positions[verts], local_skin, G @ inv_bind)      # (n, v, 3)
            centroids = P[:, where].mean(axis=2)                                          # (n, q, 3)
            new = self._inside(occupancy, centroids) & ~rest
            out[s:s + n] = (new * area).sum(axis=1) / total
        return out
