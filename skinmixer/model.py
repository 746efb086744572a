"""The data model: one rigged, skinned, animated character as plain numpy arrays.

A :class:`Model` is what every pipeline stage consumes and produces. It holds

* :class:`Mesh` - one triangle mesh (all glTF primitives and meshes merged), with a
  material index per face and optional normals, UV sets, colour sets, morph targets;
* :class:`Skeleton` - joints in topological order (a parent always precedes its
  children), rest local TRS, and bind matrices (inverses of glTF's inverse bind matrices);
* :class:`Skin` - per-vertex influences, padded to the largest influence count;
* :class:`Clip` - keyframed tracks per joint and path, with their own times and
  interpolation, plus morph-weight tracks;
* :class:`Materials` - glTF materials, textures, samplers and images carried through
  untouched (their indices renumbered to this model's own lists).

Positions are in *bind space*: the posed position of vertex ``v`` is
``sum_k w[v,k] * G[j[v,k]] @ inv(bind[j[v,k]]) @ p[v]`` with ``G`` the joints' global
transforms (glTF's skinning equation, the skinned node's own transform ignored).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np

PATHS = ("translation", "rotation", "scale")
INTERPOLATIONS = ("LINEAR", "STEP", "CUBICSPLINE")
PATH_WIDTH = {"translation": 3, "rotation": 4, "scale": 3}


@dataclass
class MorphTarget:
    """One blend shape.

    Attributes
    ----------
    name : str
    positions : (V, 3) float64 position deltas
    normals : (V, 3) float64 normal deltas or None
    weight : float, default weight of the target
    """

    name: str
    positions: np.ndarray
    normals: np.ndarray | None = None
    weight: float = 0.0


@dataclass
class Mesh:
    """Triangle mesh in bind space.

    Attributes
    ----------
    positions : (V, 3) float64
    triangles : (F, 3) int64 vertex indices
    face_material : (F,) int64 index into :attr:`Materials.materials`, -1 for the default material
    normals : (V, 3) float64 or None
    uvs : list of (V, 2) float64, TEXCOORD_0, TEXCOORD_1, ...
    colors : list of (V, 4) float64 linear RGBA, COLOR_0, ...
    morph_targets : list of MorphTarget
    """

    positions: np.ndarray
    triangles: np.ndarray
    face_material: np.ndarray
    normals: np.ndarray | None = None
    uvs: list[np.ndarray] = field(default_factory=list)
    colors: list[np.ndarray] = field(default_factory=list)
    morph_targets: list[MorphTarget] = field(default_factory=list)

    @property
    def n_vertices(self) -> int:
        return int(self.positions.shape[0])

    @property
    def n_faces(self) -> int:
        return int(self.triangles.shape[0])


@dataclass
class Skeleton:
    """Joint hierarchy in topological order (``parents[j] < j`` or -1 for a root).

    Attributes
    ----------
    names : list of str, unique
    parents : (J,) int64
    translations : (J, 3) float64 rest local translation
    rotations : (J, 4) float64 rest local rotation, unit xyzw quaternion
    scales : (J, 3) float64 rest local scale
    bind_matrices : (J, 4, 4) float64 global joint transform at bind time
    """

    names: list[str]
    parents: np.ndarray
    translations: np.ndarray
    rotations: np.ndarray
    scales: np.ndarray
    bind_matrices: np.ndarray

    @property
    def n_joints(self) -> int:
        return len(self.names)

    def index(self, name: str) -> int:
        """Index of the joint called ``name`` (KeyError if absent)."""
        return self.names.index(name)

    def children(self) -> list[list[int]]:
        """Child lists, one per joint, in index order."""
        out: list[list[int]] = [[] for _ in self.names]
        for j, p in enumerate(self.parents):
            if p >= 0:
                out[int(p)].append(j)
        return out

    def depths(self) -> np.ndarray:
        """(J,) int64 depth of each joint, roots at 0."""
        d = np.zeros(self.n_joints, dtype=np.int64)
        for j, p in enumerate(self.parents):
            if p >= 0:
                d[j] = d[p] + 1
        return d


@dataclass
class Skin:
    """Per-vertex influences, sorted by decreasing weight, padded with weight 0.

    Attributes
    ----------
    joints : (V, K) int64 joint indices (padding slots hold 0)
    weights : (V, K) float64, each row sums to 1
    """

    joints: np.ndarray
    weights: np.ndarray

    @property
    def max_influences(self) -> int:
        """Largest number of non-zero weights on one vertex."""
        if self.weights.size == 0:
            return 0
        return int((self.weights > 0).sum(axis=1).max())

    def weight_on(self, joints: np.ndarray) -> np.ndarray:
        """(V,) each vertex's total weight on the joints where ``joints`` (J,) bool is True
        (a part's presence: the weight to the joints whose geometry stays)."""
        return (self.weights * joints[self.joints]).sum(axis=1)

    def sparse(self, n_joints: int):
        """(V, n_joints) CSR weight matrix (scipy.sparse), duplicates summed, zeros dropped:
        the weights of a rig with thousands of joints without a dense V x J array."""
        import scipy.sparse as sp
        v, k = self.joints.shape
        m = sp.csr_matrix((self.weights.ravel(), (np.repeat(np.arange(v), k), self.joints.ravel())),
                          shape=(v, n_joints))
        m.eliminate_zeros()
        return m

    def dense(self, n_joints: int) -> np.ndarray:
        """(V, n_joints) float64 dense weight matrix."""
        v = self.joints.shape[0]
        out = np.zeros((v, n_joints))
        np.add.at(out, (np.repeat(np.arange(v), self.joints.shape[1]), self.joints.ravel()),
                  self.weights.ravel())
        return out


def cap_influences(joints: np.ndarray, weights: np.ndarray, k: int = 4,
                   min_weight: float = 0.0) -> tuple[np.ndarray, np.ndarray]:
    """The ``k`` largest influences of every vertex, renormalized.

    Parameters
    ----------
    joints : (V, K) int joint of each influence
    weights : (V, K) float weight of each influence
    k : int, influences kept per vertex
    min_weight : float, weights at or below it (and NaN) are dropped after the cut

    Returns
    -------
    joints : (V, k) same dtype as ``joints``, 0 where the weight is 0
    weights : (V, k) float, sorted by decreasing weight (a stable sort: of equal weights the
        lower column comes first), each row summing to 1; a row with no weight left is all
        zero, never NaN (the caller decides what such a vertex is bound to)
    """
    order = np.argsort(-weights, axis=1, kind="stable")[:, :k]
    j = np.take_along_axis(joints, order, 1)
    w = np.take_along_axis(weights, order, 1)
    if w.shape[1] < k:
        j = np.pad(j, ((0, 0), (0, k - j.shape[1])))
        w = np.pad(w, ((0, 0), (0, k - w.shape[1])))
    w = np.where(w > min_weight, w, 0.0)
    s = w.sum(axis=1, keepdims=True)
    w = w / np.where(s > 0, s, 1.0)
    return np.where(w > 0, j, 0), w


@dataclass
class Track:
    """Keyframes of one joint property.

    Attributes
    ----------
    joint : int
    path : str, one of ``"translation"``, ``"rotation"``, ``"scale"``
    times : (K,) float64, strictly increasing
    values : (K, C) float64 for LINEAR / STEP; (K, 3, C) for CUBICSPLINE as
        (in-tangent, value, out-tangent); C = 3, or 4 for rotations
    interpolation : str, one of ``"LINEAR"``, ``"STEP"``, ``"CUBICSPLINE"``
    """

    joint: int
    path: str
    times: np.ndarray
    values: np.ndarray
    interpolation: str = "LINEAR"


@dataclass
class MorphTrack:
    """Keyframes of morph-target weights.

    Attributes
    ----------
    targets : (M,) int64 indices into :attr:`Mesh.morph_targets`
    times : (K,) float64
    values : (K, M) float64, or (K, 3, M) for CUBICSPLINE
    interpolation : str
    """

    targets: np.ndarray
    times: np.ndarray
    values: np.ndarray
    interpolation: str = "LINEAR"


@dataclass
class Clip:
    """One animation: tracks over joints (at most one per joint and path)."""

    name: str
    tracks: list[Track] = field(default_factory=list)
    morph_tracks: list[MorphTrack] = field(default_factory=list)

    @property
    def start(self) -> float:
        times = [t.times[0] for t in self.tracks] + [t.times[0] for t in self.morph_tracks]
        return float(min(times)) if times else 0.0

    @property
    def end(self) -> float:
        times = [t.times[-1] for t in self.tracks] + [t.times[-1] for t in self.morph_tracks]
        return float(max(times)) if times else 0.0

    @property
    def duration(self) -> float:
        return self.end - self.start


@dataclass
class Image:
    """An image carried through untouched."""

    data: bytes
    mime_type: str
    name: str | None = None


@dataclass
class Materials:
    """glTF materials and what they reference, as JSON dicts renumbered to these lists.

    ``materials[i]`` texture references (``{"index": k, ...}`` in any ``*Texture``
    field) point into ``textures``; ``textures[k]["source"]`` into ``images`` and
    ``textures[k]["sampler"]`` into ``samplers``. ``extensions`` lists the glTF
    extension names these dicts use.
    """

    materials: list[dict] = field(default_factory=list)
    textures: list[dict] = field(default_factory=list)
    samplers: list[dict] = field(default_factory=list)
    images: list[Image] = field(default_factory=list)
    extensions: list[str] = field(default_factory=list)


@dataclass
class Model:
    """A rigged, skinned, animated character."""

    name: str
    mesh: Mesh
    skeleton: Skeleton
    skin: Skin
    clips: list[Clip] = field(default_factory=list)
    materials: Materials = field(default_factory=Materials)

    def clip(self, name: str) -> Clip:
        """The clip called ``name`` (KeyError if absent)."""
        for c in self.clips:
            if c.name == name:
                return c
        raise KeyError(name)
