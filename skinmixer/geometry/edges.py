"""Edges of a triangle mesh, and welding by position.

Character meshes split vertices along UV and normal seams; topology questions (borders,
components, the faces across an edge) are asked after :func:`weld_by_position`.
"""

from __future__ import annotations

import collections
import hashlib
import threading

import numpy as np


def face_edges(F: np.ndarray, sort: bool = False) -> np.ndarray:
    """(3F, 2) the edges (0, 1), (1, 2), (2, 0) of every face, face by face.

    With ``sort`` each row is (min, max): the undirected edge.
    """
    e = np.asarray(F)[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    return np.sort(e, axis=1) if sort else e


def edge_keys(F: np.ndarray, n: int | None = None) -> np.ndarray:
    """(3F,) int64 key ``min * n + max`` of every face edge of :func:`face_edges`, face by
    face; ``n`` (default ``F.max() + 1``) bounds the vertex indices. One key per edge sorts
    and compares as the (min, max) pair does, at a third of the memory (issue 17)."""
    F = np.asarray(F, dtype=np.int64)
    if n is None:
        n = int(F.max()) + 1 if F.size else 1
    a, b = F, np.roll(F, -1, axis=1)
    return (np.minimum(a, b) * n + np.maximum(a, b)).ravel()


def unique_ids(x: np.ndarray) -> np.ndarray:
    """``np.unique(x)`` of an integer array, by one sort: numpy 2.3+'s hash-table unique,
    which a plain call takes, was 6-18x slower on mesh-sized index arrays (2.7M corners:
    1.0 s against 0.17 s), and the report and the fusion call it on every mesh."""
    s = np.sort(np.asarray(x).ravel())
    return s[np.r_[True, s[1:] != s[:-1]]] if s.size else s


def sorted_member(sorted_keys: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(k,) bool: is each of ``q`` (k,) in the sorted array ``sorted_keys``? (binary search:
    edge keys tested against a mesh's, where Python sets of tuples cost 10x more)"""
    if not len(sorted_keys):
        return np.zeros(len(q), dtype=bool)
    at = np.minimum(np.searchsorted(sorted_keys, q), len(sorted_keys) - 1)
    return sorted_keys[at] == q


def unique_pairs(e: np.ndarray, return_inverse: bool = False, return_counts: bool = False):
    """``np.unique(e, axis=0)`` for (n, 2) non-negative integer pairs, several times faster
    (one int64 key per pair, a 1-D unique), in the same lexicographic order.

    Returns the unique pairs (u, 2) int64, then the (n,) inverse and the (u,) counts where
    asked, as np.unique does."""
    e = np.asarray(e, dtype=np.int64).reshape(-1, 2)
    n = int(e.max()) + 1 if len(e) else 1
    key = e[:, 0] * n + e[:, 1]
    out = (np.unique(key, return_inverse=return_inverse, return_counts=return_counts)
           if return_inverse or return_counts else unique_ids(key))
    keys, rest = (out[0], out[1:]) if isinstance(out, tuple) else (out, ())
    pairs = np.stack([keys // n, keys % n], axis=1)
    return (pairs, *[r.reshape(-1) for r in rest]) if rest else pairs


def edge_counts(F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Undirected edges (E, 2), sorted, and how many triangles use each (E,)."""
    F = np.asarray(F)
    n = int(F.max()) + 1 if F.size else 1
    keys, counts = np.unique(edge_keys(F, n), return_counts=True)
    return np.stack([keys // n, keys % n], axis=1), counts


def weld_by_position(V: np.ndarray) -> np.ndarray:
    """(V,) int64 canonical index per vertex: vertices with identical positions share the
    index of the first of them.

    Remembered by content for the last few meshes (issue 17: the fusion, the transfer and
    the report each weld the same dense meshes; the digest costs a tenth of the weld)."""
    V = np.ascontiguousarray(V, dtype=np.float64) + 0.0          # -0.0 and 0.0 are one position
    key = (V.shape, hashlib.blake2b(V.data, digest_size=16).digest())
    with _WELD_LOCK:
        hit = _WELDS.get(key)
        if hit is not None:
            _WELDS.move_to_end(key)
            return hit.copy()
    out = _first_of_equal_rows(V)
    with _WELD_LOCK:
        _WELDS[key] = out.copy()
        while len(_WELDS) > 8:
            _WELDS.popitem(last=False)
    return out


def _first_of_equal_rows(V: np.ndarray) -> np.ndarray:
    """(n,) int64 index of the first row of V (n, 3) float64 equal to each row.

    Rows are grouped by a 64-bit hash of their bits, sorted (one int64 sort: 4-5x faster
    than sorting the 24-byte rows themselves); rows that share a hash must be equal, which
    is checked, and a collision falls back to the exact sort of the rows."""
    if not len(V):
        return np.zeros(0, dtype=np.int64)
    if V.ndim != 2:
        return _first_by_sort(V)
    bits = V.view(np.uint64).reshape(len(V), -1)
    key = _row_hash(bits)
    order = np.argsort(key)
    ko = key[order]
    same_key = ko[1:] == ko[:-1]
    pairs = np.nonzero(same_key)[0]
    if (bits[order[pairs]] != bits[order[pairs + 1]]).any():
        return _first_by_sort(V.view(np.dtype((np.void, V.dtype.itemsize * V.shape[1]))).ravel())
    starts = np.nonzero(np.r_[True, ~same_key])[0]        # runs of equal rows, in sorted order
    first = np.minimum.reduceat(order, starts)             # each run's smallest index
    out = np.empty(len(V), dtype=np.int64)
    out[order] = np.repeat(first, np.diff(np.r_[starts, len(V)]))
    return out


def _first_by_sort(rows: np.ndarray) -> np.ndarray:
    _, first, inverse = np.unique(rows, return_index=True, return_inverse=True)
    return first[inverse.reshape(-1)].astype(np.int64)


def _row_hash(bits: np.ndarray) -> np.ndarray:
    """(n,) uint64 hash of each row of ``bits`` (n, c) uint64."""
    key = np.zeros(len(bits), dtype=np.uint64)
    for k in range(bits.shape[1]):
        key = (key ^ bits[:, k]) * np.uint64(0x9E3779B97F4A7C15)
        key ^= key >> np.uint64(29)
    return key


_WELDS: collections.OrderedDict = collections.OrderedDict()
_WELD_LOCK = threading.Lock()


def face_pairs(V: np.ndarray, F: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """(E,), (E,) the two faces on each edge used by exactly two faces, after welding
    vertices by position (UV-seam copies of a vertex are one); non-manifold fans are left out."""
    key = edge_keys(weld_by_position(V)[F], len(V))
    order = np.argsort(key, kind="stable")
    k, f = key[order], order // 3
    same = k[1:] == k[:-1]
    two = same & ~np.r_[same[1:], False] & ~np.r_[False, same[:-1]]
    return f[:-1][two], f[1:][two]


def edge_faces(F: np.ndarray) -> dict[tuple[int, int], list[int]]:
    """{(a, b) with a < b: [faces using the edge]}, faces in increasing order.

    A plain dict, for the remesher's local edits, which change it one edge at a time.
    """
    ef: dict[tuple[int, int], list[int]] = {}
    for fi, (a, b, c) in enumerate(np.asarray(F).tolist()):
        for u, v in ((a, b), (b, c), (c, a)):
            ef.setdefault((u, v) if u < v else (v, u), []).append(fi)
    return ef


def mean_edge_length(V: np.ndarray, F: np.ndarray) -> float:
    """Mean length of the faces' edges (each interior edge counted twice), 0 without faces."""
    e = face_edges(F)
    return float(np.linalg.norm(V[e[:, 0]] - V[e[:, 1]], axis=1).mean()) if len(F) else 0.0
