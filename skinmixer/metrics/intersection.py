"""Self-intersection of the output clips (contract 3's ``self_intersection``; issue 16, the
paper's second open limit of section 10.1).

A part is the output faces preserved from one input model. Per clip and sampled frame, a
part's faces are tested against every other part by the generalized winding number (> 1/2:
inside): the figure is the largest share of a part's area newly inside another (what is
inside at rest subtracted), faces within ``NEAR_JUNCTION`` junction edge lengths of the
junction left out (the seam is where the two surfaces meet by design). The other part is
a proxy: its faces and the junction's, vertex-clustered on a grid, every proxy vertex an
output vertex so that it poses with the skin; and at most ``MAX_QUERY`` faces of a part
are tested, spread over it. Both bound the cost per frame whatever the mesh density.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.spatial import cKDTree

from ..geometry import native
from ..geometry.cluster import cluster_vertices
from ..geometry.edges import unique_ids
from ..model import Clip, Model, Skin
from ..skinning import lbs_many, poses, skinning_matrices, weight_matrix

NEAR_JUNCTION = 2.0   # faces this many junction edge lengths from the junction are not tested
MAX_QUERY = 1500      # faces of a part tested per frame, at most
PROXY_CELLS = 48      # the other part's proxy: its vertices clustered this many cells across the diagonal
FRAMES = 16           # frames sampled per clip, at most (every frame of a shorter clip)


@dataclass
class Parts:
    """What :func:`self_intersection` needs of one output mesh, found once per mix.

    Attributes
    ----------
    vertices : (n,) output vertices that are posed (the query faces' and the proxies')
    query : per part, ((q, 3) corners of its tested faces, into ``vertices``; (q,) their rest areas)
    proxy : per part, (k, 3) triangles of its proxy, into ``vertices``
    inside : {(a, b): (q,) bool} part a's tested faces already inside part b at rest
    weights : (n, J) sparse skin weights of ``vertices`` (posed at every clip: built once)
    """

    vertices: np.ndarray
    query: list
    proxy: list
    inside: dict
    weights: object = None


def intersection_parts(model: Model, face_model: np.ndarray, max_query: int = MAX_QUERY,
                       proxy_cells: int = PROXY_CELLS) -> Parts | None:
    """The parts of an output mesh (``face_model`` (F,): the input model of each face, -1 on
    the junction), or None with fewer than two; at most ``max_query`` tested faces per part,
    proxies clustered ``proxy_cells`` cells across the diagonal."""
    V, T = model.mesh.positions, model.mesh.triangles
    labels = [int(m) for m in unique_ids(face_model) if m >= 0]
    if len(labels) < 2:
        return None
    junction = face_model < 0
    diag = float(np.linalg.norm(np.ptp(V, axis=0))) or 1.0
    centroid = V[T].mean(axis=1)
    area = 0.5 * np.linalg.norm(np.cross(V[T[:, 1]] - V[T[:, 0]], V[T[:, 2]] - V[T[:, 0]]), axis=1)
    far = np.ones(len(T), dtype=bool)
    if junction.any():
        jt = V[T[junction]]
        edge = float(np.linalg.norm(jt - np.roll(jt, -1, axis=1), axis=2).mean())
        d, _ = cKDTree(V[unique_ids(T[junction])]).query(centroid, workers=-1)
        far = d > NEAR_JUNCTION * edge
    cell = diag / proxy_cells
    query, proxy = [], []
    for m in labels:
        faces = np.nonzero((face_model == m) & far & (area > 0))[0]
        faces = faces[::-(-len(faces) // max_query)] if len(faces) > max_query else faces
        query.append((T[faces], area[faces]))
        proxy.append(cluster_vertices(V, T[(face_model == m) | junction], cell))
    used = unique_ids(np.concatenate([q.ravel() for q, _ in query] + [p.ravel() for p in proxy]))
    remap = -np.ones(len(V), dtype=np.int64)
    remap[used] = np.arange(len(used))
    query = [(remap[q], a) for q, a in query]
    proxy = [remap[p] for p in proxy]
    P = V[used]
    inside = {(a, b): _inside(P, query[a][0], proxy[b]) for a in range(len(labels)) for b in range(len(labels)) if a != b}
    W = weight_matrix(Skin(model.skin.joints[used], model.skin.weights[used]), model.skeleton.n_joints)
    return Parts(used, query, proxy, inside, W)


def _inside(P: np.ndarray, corners: np.ndarray, proxy: np.ndarray) -> np.ndarray:
    """(q,) bool: the centroids of the faces ``corners`` (q, 3) inside the proxy (winding > 1/2)."""
    if not len(corners) or not len(proxy):
        return np.zeros(len(corners), dtype=bool)
    return native.inside(P, proxy, P[corners].mean(axis=1))


def frame_shares(model: Model, clip: Clip, parts: Parts, times: np.ndarray, G: np.ndarray | None = None) -> np.ndarray:
    """(T,) per time, the largest share over ordered pairs of parts of one part's tested area
    newly inside the other; ``G`` (T, J, 4, 4): the clip's joint transforms at ``times`` when
    already known (a model without morph targets is then skinned without posing it again)."""
    if G is not None and not model.mesh.morph_targets:
        v = parts.vertices
        skin = Skin(model.skin.joints[v], model.skin.weights[v])
        M = skinning_matrices(model.skeleton, G)
        P = lbs_many(model.mesh.positions[v], skin, M, parts.weights)
    else:
        P = poses(model, clip, times, vertices=parts.vertices, batched=True, W=parts.weights)
    out = np.zeros(len(times))
    for (a, b), rest in parts.inside.items():
        corners, area = parts.query[a]
        total = float(area.sum())
        if total <= 0:
            continue
        for k in range(len(times)):
            new = _inside(P[k], corners, parts.proxy[b]) & ~rest
            out[k] = max(out[k], float(area[new].sum()) / total)
    return out


def sampled_frames(clip: Clip, frames: int = FRAMES) -> np.ndarray:
    """(n,) indices of at most ``frames`` of the clip's frame times, evenly spread (all of a
    shorter clip)."""
    n = len(clip.tracks[0].times)
    return np.linspace(0, n - 1, frames).round().astype(np.int64) if n > frames else np.arange(n)


def sampled_times(clip: Clip, frames: int = FRAMES) -> np.ndarray:
    """At most ``frames`` of the clip's frame times, evenly spread (all of a shorter clip)."""
    return clip.tracks[0].times[sampled_frames(clip, frames)]


def self_intersection(model: Model, clip: Clip, parts: Parts | None, G: np.ndarray | None = None) -> float:
    """The largest share, over sampled frames and ordered pairs of parts, of one part's tested
    area newly inside the other (0 with fewer than two parts or no tracks). ``G`` (T, J, 4, 4):
    the clip's joint transforms at every one of its frame times, when already known."""
    if parts is None or not clip.tracks:
        return 0.0
    k = sampled_frames(clip)
    return float(frame_shares(model, clip, parts, clip.tracks[0].times[k], None if G is None else G[k]).max())
