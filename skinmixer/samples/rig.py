"""Rigging for the generated samples: skeleton, heat-diffusion skin weights, keyframed clips.

Weights follow Baran & Popovic 2007 ("Automatic rigging and animation of 3D characters"):
for every bone j solve ``(-L + M H) w_j = M H p_j`` with L the cotangent Laplacian, M the
mass matrix, H the heat a vertex receives from its nearest bone (1 / d^2) and p_j = 1 where
bone j is that nearest bone. Per body part only the bones that part wraps are candidates
(an arm vertex never takes weight from the spine it happens to be near), which stands in
for Pinocchio's visibility test. The result is smooth falloff across joints, capped to the
4 largest influences.
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.linalg import splu

from ..geometry import native
from ..model import Clip, Skeleton, Skin, Track
from ..transforms import euler_to_quat, quat_normalize

FPS = 30


@dataclass
class Rig:
    """Joints in topological order with world rest positions (bind rotations are identity)."""

    names: list[str] = field(default_factory=list)
    parents: list[int] = field(default_factory=list)
    positions: list[np.ndarray] = field(default_factory=list)
    tips: dict[int, np.ndarray] = field(default_factory=dict)

    def add(self, name: str, parent: str | None, pos, tip=None) -> str:
        self.names.append(name)
        self.parents.append(self.names.index(parent) if parent else -1)
        self.positions.append(np.asarray(pos, dtype=np.float64))
        if tip is not None:
            self.tips[len(self.names) - 1] = np.asarray(tip, dtype=np.float64)
        return name

    def __getitem__(self, name: str) -> np.ndarray:
        return self.positions[self.names.index(name)]

    def skeleton(self) -> Skeleton:
        P = np.array(self.positions)
        par = np.array(self.parents, dtype=np.int64)
        local = P - np.where(par[:, None] >= 0, P[np.maximum(par, 0)], 0.0)
        J = len(self.names)
        bind = np.tile(np.eye(4), (J, 1, 1))
        bind[:, :3, 3] = P
        return Skeleton(list(self.names), par, local, np.tile([0.0, 0, 0, 1], (J, 1)), np.ones((J, 3)), bind)

    def bones(self) -> tuple[np.ndarray, np.ndarray]:
        """Segments (S, 2, 3) and the joint each belongs to (S,): joint -> child, or joint -> tip."""
        segs, owner = [], []
        for j, p in enumerate(self.positions):
            kids = [c for c, q in enumerate(self.parents) if q == j]
            ends = [self.positions[c] for c in kids] + ([self.tips[j]] if j in self.tips else [])
            if not ends:
                ends = [p + 1e-3 * np.array([0, 1.0, 0])]
            for e in ends:
                segs.append((p, e))
                owner.append(j)
        return np.array(segs), np.array(owner)


def _point_segment_distance(V: np.ndarray, seg: np.ndarray) -> np.ndarray:
    """(V, S) distances from points to segments."""
    a, b = seg[:, 0], seg[:, 1]
    ab = b - a
    t = np.einsum("vsk,sk->vs", V[:, None] - a[None], ab) / np.maximum((ab * ab).sum(1), 1e-18)
    t = np.clip(t, 0, 1)
    closest = a[None] + t[..., None] * ab[None]
    return np.linalg.norm(V[:, None] - closest, axis=2)


def heat_weights(V: np.ndarray, F: np.ndarray, rig: Rig, allowed: np.ndarray, rigid: np.ndarray) -> Skin:
    """Smooth skin weights by heat diffusion.

    Parameters
    ----------
    V : (n, 3) welded positions, F : (m, 3) triangles
    allowed : (n, J) bool, the joints each vertex may take as its nearest bone
    rigid : (n,) int, a joint for vertices bound rigidly (props), else -1

    Returns
    -------
    Skin with at most 4 influences per vertex, rows summing to 1.
    """
    segs, owner = rig.bones()
    J = len(rig.names)
    d = _point_segment_distance(V, segs)
    d[~allowed[:, owner]] = np.inf
    nearest = np.argmin(d, axis=1)
    dmin = np.maximum(d[np.arange(len(V)), nearest], 1e-3 * np.ptp(V, axis=0).max())
    H = 1.0 / dmin ** 2
    L = native.cotmatrix(V, F)
    M = native.massmatrix(V, F, native.MASSMATRIX_TYPE_VORONOI)
    A = (-L + M @ sp.diags(H)).tocsc()
    lu = splu(A)
    W = np.zeros((len(V), J))
    mh = M @ H
    for s in np.unique(owner[nearest]):
        rhs = np.where(owner[nearest] == s, mh, 0.0)
        W[:, s] += lu.solve(rhs)
    # Heat weights switch sharply where a thin appendage (thumb, fin, paw) meets its parent;
    # an implicit diffusion over about two edge lengths gives the falloff an artist paints.
    edge = np.linalg.norm(V[F[:, 0]] - V[F[:, 1]], axis=1).mean()
    smooth = splu((M - (2.0 * edge) ** 2 * L).tocsc())
    W = smooth.solve(M @ np.clip(W, 0, None))
    W = np.clip(W, 0, None)
    W[W < 0.01] = 0.0
    fixed = rigid >= 0
    W[fixed] = 0.0
    W[fixed, rigid[fixed]] = 1.0
    empty = W.sum(axis=1) <= 0
    W[empty, owner[nearest[empty]]] = 1.0
    order = np.argsort(-W, axis=1, kind="stable")[:, :4]
    w = np.take_along_axis(W, order, 1)
    w /= w.sum(axis=1, keepdims=True)
    j = np.where(w > 0, order, 0)
    return Skin(j.astype(np.int64), w)


def keyed_clip(name: str, rig: Rig, duration: float, rotations: dict, root_translation=None,
               root: str | None = None, loop: bool = True) -> Clip:
    """A clip keyed at 30 keys per second.

    Parameters
    ----------
    rotations : {joint name: f(phase (K,)) -> (K, 3) XYZ Euler degrees}, phase in [0, 1]
    root_translation : f(phase, t) -> (K, 3) offset added to ``root``'s rest translation
    loop : the last key repeats the first exactly (cycles), so the clip loops seamlessly
    """
    frames = int(round(duration * FPS))
    t = np.arange(frames + 1) / FPS
    phase = t / duration
    sk_local = rig.skeleton().translations
    tracks = []
    for jname, f in rotations.items():
        j = rig.names.index(jname)
        q = euler_to_quat(f(phase))
        if loop:
            q[-1] = q[0]
        q = np.round(q, 7)   # keys on a fixed grid: the same on every machine
        tracks.append(Track(j, "rotation", np.round(t, 6), quat_normalize(q)))
    if root_translation is not None:
        j = rig.names.index(root)
        off = root_translation(phase, t)
        tracks.append(Track(j, "translation", np.round(t, 6), np.round(sk_local[j] + off, 6)))
    return Clip(name, tracks)


def wave(phase, amp, shift=0.0, cycles=1.0, base=0.0):
    """amp * sin(2 pi (cycles * phase - shift)) + base, as a function ready for one axis."""
    return base + amp * np.sin(2 * np.pi * (cycles * phase - shift))


def axes(x=0.0, y=0.0, z=0.0):
    """A rotation function from per-axis callables / constants of phase."""
    def f(phase):
        out = [c(phase) if callable(c) else np.full_like(phase, c) for c in (x, y, z)]
        return np.stack(out, axis=1)
    return f
