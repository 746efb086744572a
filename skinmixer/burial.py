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
occupancy grid of the rest pose built once) is the frame's cost (:meth:`RestBody.cost`).

Where the part and the clip's driven joints meet at one joint (either side is that joint's
subtree: a tail on a body, a torso on a quadruped, an arm), the body is also posed as the
clip poses it (:meth:`RestBody.posed_cost`): both sides are compared in the frame of that
joint's parent moved to the joint, where the part's place depends only on its own
rotations and the rest's only on the clip's, so K clip frames x C candidates cost K winding
trees (of a clustered proxy of the rest) and C posings, not K x C posings. A driver's limb
swinging into the completed part then costs too (the man's stride through the tail lowered
in the fox's Survey: 26 % of a part's area inside at the worst frame without it, 1 % with it).
The report's ``self_intersection`` measures the real clip.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import cKDTree

from .geometry import native
from .geometry.cluster import cluster_vertices
from .geometry.edges import unique_ids
from .model import Model, Skin
from .skinning import lbs_many, tree_products, weight_matrix, with_ancestors
from .transforms import trs_to_matrix

QUERY = 300          # faces of a part tried per candidate frame, at most
GRID = 40            # occupancy cells across the output's diagonal
NEAR_JUNCTION = 2.0  # faces this many junction edge lengths from the junction are not tried
BATCH = 256          # candidate frames posed at once
PROXY_CELLS = 48     # the body posed by a clip, as a proxy: vertices clustered this many cells across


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
        self.others: dict[str, np.ndarray] = {}      # (k, 3) the other inputs' faces, per part
        labels = [int(m) for m in unique_ids(face_model) if m >= 0]
        if len(labels) < 2:
            return
        lo, hi = V.min(axis=0), V.max(axis=0)
        self.diagonal = float(np.linalg.norm(hi - lo)) or 1.0
        self.cell = self.diagonal / GRID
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
            inside = native.inside(V, others, grid).reshape(tuple(self.shape))
            corners = T[faces]
            self.parts[self.names[m]] = (corners, area[faces], inside, self._inside(inside, V[corners].mean(axis=1)))
            self.others[self.names[m]] = others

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
        out = np.zeros(len(rotations))
        for s, centroids in self._centroids(model_name, joints, rotations):
            new = self._inside(occupancy, centroids) & ~rest
            out[s:s + len(centroids)] = (new * area).sum(axis=1) / (float(area.sum()) or 1.0)
        return out

    def _centroids(self, model_name: str, joints: np.ndarray, rotations: np.ndarray, frame: int = -1):
        """Batches (start, (n, q, 3)) of the part's sampled face centroids posed with each of
        ``rotations`` (C, n, 4) on ``joints``, every other joint at rest; with ``frame`` (a
        joint), in the frame of that joint's parent moved to the joint (see :meth:`posed_cost`)."""
        corners = self.parts[model_name][0]
        sk, skin = self.model.skeleton, self.model.skin
        verts = unique_ids(corners)
        where = np.searchsorted(verts, corners)
        # Forward kinematics of the joints these vertices use and their ancestors only.
        used = unique_ids(skin.joints[verts][skin.weights[verts] > 0])
        sub, at, parents = with_ancestors(sk.parents, used if frame < 0 else np.append(used, sk.parents[frame]))
        moved = np.isin(joints, sub)
        local_skin = Skin(at[skin.joints[verts]].clip(0), np.where(at[skin.joints[verts]] >= 0, skin.weights[verts], 0.0))
        inv_bind = np.linalg.inv(sk.bind_matrices[sub])
        for s in range(0, len(rotations), BATCH):
            R = np.broadcast_to(sk.rotations[sub], (len(rotations[s:s + BATCH]), len(sub), 4)).copy()
            R[:, at[joints[moved]]] = rotations[s:s + BATCH][:, moved]
            n = len(R)
            L = trs_to_matrix(np.broadcast_to(sk.translations[sub], (n, len(sub), 3)), R,
                              np.broadcast_to(sk.scales[sub], (n, len(sub), 3)))
            G = tree_products(parents, L, np.matmul, item_dims=2)
            P = lbs_many(self.model.mesh.positions[verts], local_skin, G @ inv_bind)      # (n, v, 3)
            centroids = P[:, where].mean(axis=2)                                          # (n, q, 3)
            if frame >= 0:
                centroids = _to_frame(centroids, _joint_frame(G[:, at[sk.parents[frame]]], sk.translations[frame]))
            yield s, centroids

    def posed_cost(self, model_name: str, joints: np.ndarray, rotations: np.ndarray, poses: np.ndarray,
                   frame: int, memo: dict | None = None) -> np.ndarray | None:
        """(K, C) the share of the part's sampled area newly inside the rest of the body posed
        as the clip poses it at K of its frames, for C candidate poses of the part.

        The part and the rest of the body meet at ``frame``, a joint whose subtree is one of
        the two and the rest of the skeleton the other: both are compared in the frame of
        that joint's parent moved to the joint, where the part's place depends on its own
        rotations only and the rest's on the clip's only. So a driver's limb swinging into a
        completed part (the man's stride through the tail the fox's Survey lowers) costs,
        without posing every (clip frame, candidate) pair.

        Parameters
        ----------
        rotations : (C, n, 4) local rotations of the output ``joints`` (n,), the part's
        poses : (K, J, 4, 4) local transforms of every output joint at K frames of the clip
            (the part's joints at rest)
        memo : keeps the candidates' centroids between clips (keyed by the part, its joints
            and the frame), as they do not depend on the clip
        """
        if model_name not in self.parts or frame < 0 or self.model.skeleton.parents[frame] < 0:
            return None
        corners, area, _, _ = self.parts[model_name]
        sk, skin, V = self.model.skeleton, self.model.skin, self.model.mesh.positions
        key = ("posed", model_name, np.asarray(joints).tobytes(), frame)
        memo = {} if memo is None else memo
        if key not in memo:
            cents = np.concatenate([c for _, c in self._centroids(model_name, joints, rotations, frame)])
            G0 = tree_products(sk.parents, trs_to_matrix(sk.translations, sk.rotations, sk.scales), np.matmul, 2)
            F0 = _joint_frame(G0[sk.parents[frame]], sk.translations[frame])
            rest_c = _to_frame(V[corners].mean(axis=1), F0)
            # Occupancy is only ever read in the cells the part's centroids fall in, over all
            # its candidate poses and at rest: the winding numbers are taken there alone.
            cell = np.rint(np.concatenate([cents.reshape(-1, 3), rest_c]) / self.cell)
            ijk = cell.astype(np.int64) - cell.min(axis=0).astype(np.int64)
            span = ijk.max(axis=0) + 1       # one int64 key per cell: a 1-D unique, not over rows
            _, first, inv = np.unique((ijk[:, 0] * span[1] + ijk[:, 1]) * span[2] + ijk[:, 2], return_index=True,
                                      return_inverse=True)
            points, inv = self.cell * cell[first], inv.ravel()
            # The rest of the body as a proxy of its own vertices clustered PROXY_CELLS across
            # the diagonal (the report's measure uses the same): one winding tree per clip
            # frame over a few hundred faces, not thousands.
            others = cluster_vertices(V, self.others[model_name], self.diagonal / PROXY_CELLS)
            ov = unique_ids(others)
            oth = np.searchsorted(ov, others)
            at_rest = native.inside(_to_frame(V[ov], F0), oth, points)
            n = cents.shape[0] * cents.shape[1]
            oskin = Skin(skin.joints[ov], skin.weights[ov])
            memo[key] = (points, inv[:n].reshape(cents.shape[:2]), ov, oskin, weight_matrix(oskin, sk.n_joints), oth,
                         at_rest[inv[n:]])
        points, cell_of, ov, oskin, W, oth, rest = memo[key]
        inv_bind = np.linalg.inv(sk.bind_matrices)
        total = float(area.sum()) or 1.0
        out = np.zeros((len(poses), len(cell_of)))
        G = tree_products(sk.parents, poses, np.matmul, item_dims=2)                       # (K, J, 4, 4)
        Pv = _to_frame(lbs_many(V[ov], oskin, G @ inv_bind, W),
                       _joint_frame(G[:, sk.parents[frame]], poses[:, frame, :3, 3]))      # (K, v, 3)
        for k in range(len(poses)):
            new = native.inside(Pv[k], oth, points)[cell_of] & ~rest
            out[k] = (new * area).sum(axis=1) / total
        return out


def _joint_frame(parent_global: np.ndarray, translation: np.ndarray) -> np.ndarray:
    """(..., 4, 4) a joint's parent's global transform (..., 4, 4), moved to the joint by its
    local ``translation`` (3,) or (..., 3): the joint's frame without its own rotation."""
    T = np.broadcast_to(np.eye(4), parent_global.shape).copy()
    T[..., :3, 3] = translation
    return parent_global @ T


def _to_frame(points: np.ndarray, frame: np.ndarray) -> np.ndarray:
    """Points (..., p, 3) expressed in ``frame`` ((..., 4, 4), one per leading index or one)."""
    inv = np.linalg.inv(frame)
    return np.einsum("...ij,...pj->...pi", inv[..., :3, :3], points) + inv[..., None, :3, 3]

