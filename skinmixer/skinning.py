"""CPU reference skinning: clip sampling, forward kinematics, LBS and DQS.

Used by tests, by the quality metrics of the report, and to pose meshes inside the
pipeline. Everything is vectorized numpy.
"""

from __future__ import annotations

import dataclasses
import functools

import numpy as np

from .keyframes import sample_track, sample_tracks
from .model import Clip, Mesh, Model, Skeleton, Skin
from .transforms import invert_affine, matrix_to_quat, quat_mul, quat_to_matrix, trs_to_matrix


def local_poses(skeleton: Skeleton, clip: Clip | None, times) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Local TRS of every joint at ``times``.

    Returns
    -------
    T : (N, J, 3), R : (N, J, 4), S : (N, J, 3); joints without a track keep their rest value.
    """
    t = np.atleast_1d(np.asarray(times, dtype=np.float64))
    n = t.size
    T = np.repeat(skeleton.translations[None], n, axis=0)
    R = np.repeat(skeleton.rotations[None], n, axis=0)
    S = np.repeat(skeleton.scales[None], n, axis=0)
    if clip is not None:
        # Tracks keyed alike (the same times, interpolation and path) are sampled together.
        groups: dict[tuple, list] = {}
        for tr in clip.tracks:
            groups.setdefault((tr.path, tr.interpolation, tr.times.tobytes()), []).append(tr)
        for (path, _, _), trs in groups.items():
            target = {"translation": T, "rotation": R, "scale": S}[path]
            target[:, [tr.joint for tr in trs]] = sample_tracks(trs, t)
    return T, R, S


def global_transforms(skeleton: Skeleton, T: np.ndarray, R: np.ndarray, S: np.ndarray) -> np.ndarray:
    """Forward kinematics.

    Parameters
    ----------
    T, R, S : (..., J, 3), (..., J, 4), (..., J, 3) local TRS

    Returns
    -------
    (..., J, 4, 4) global joint transforms (see :func:`tree_products`).
    """
    return tree_products(skeleton.parents, trs_to_matrix(T, R, S), np.matmul, item_dims=2)


def with_ancestors(parents: np.ndarray, joints) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The smallest tree holding ``joints`` and all their ancestors, for forward kinematics
    over a part of a big rig (its feet cost their legs, not 3,000 joints).

    Returns
    -------
    sub : (s,) the joints of that tree, ascending (parents before children); at : (J,) each
    joint's index in ``sub`` (-1 outside it); sub_parents : (s,) parents within ``sub``
    """
    need = np.zeros(len(parents), dtype=bool)
    for j in np.asarray(joints, dtype=np.int64):
        while j >= 0 and not need[j]:
            need[j] = True
            j = parents[j]
    sub = np.nonzero(need)[0]
    at = -np.ones(len(parents), dtype=np.int64)
    at[sub] = np.arange(len(sub))
    return sub, at, np.where(parents[sub] >= 0, at[np.maximum(parents[sub], 0)], -1)


def tree_products(parents: np.ndarray, local: np.ndarray, mul, item_dims: int) -> np.ndarray:
    """Root-to-joint products ``local[root] * ... * local[parent] * local[j]`` for every joint.

    Parameters
    ----------
    parents : (J,) int, parents before children (-1 at a root)
    local : (..., J, *item) one factor per joint (item: (4, 4) matrices, (4,) quaternions)
    mul : product of two such arrays (np.matmul, quat_mul)
    item_dims : number of trailing item dimensions

    Returns
    -------
    Array like ``local``, computed level by level: one product per depth over the joints
    at that depth, the levels sorted once (a 3,000-joint chain costs 3,000 small products,
    not 3,000 scans of the whole skeleton; quaternions along a chain of more than ``CHAIN``
    levels, in blocks: :func:`_chain_products`).
    """
    lead = (slice(None),) * (local.ndim - item_dims - 1)
    out = local.copy()
    for idx, par in _levels(np.asarray(parents, dtype=np.int64).tobytes()):
        if isinstance(idx, tuple) and item_dims == 1:
            _chain_products(out, local, idx, par, mul, lead)
        elif isinstance(idx, tuple):
            # Matrices: np.matmul's cost is per 4 x 4 product, not per call, so blocks (which
            # multiply twice) do not pay; one level at a time, as for short runs.
            for j in idx:
                out[lead + (j,)] = mul(out[lead + (par,)], local[lead + (j,)])
                par = j
        else:
            out[lead + (idx,)] = mul(out[lead + (par,)], local[lead + (idx,)])
    return out


CHAIN = 64      # a run of more single-joint levels than this is scanned in blocks (quaternions)


def _chain_products(out, local, chain: tuple, par: int, mul, lead) -> None:
    """``out`` (..., J, 4) quaternions along a long chain of joints (each the only joint of
    its depth, each the parent of the next, ``par`` the first one's parent), in about
    2 sqrt(n) vectorized products instead of n: the chain is cut into blocks of ``CHAIN``; the running products
    inside every block are formed side by side, the blocks' totals chained, and each block
    then put after the product of all before it (a 3,000-joint chain: 3,000 products of a
    few frames each took most of a mix)."""
    idx = np.array(chain)
    n = len(idx)
    nb = -(-n // CHAIN)
    ax = local.ndim - 2
    x = np.take(local, idx, axis=ax)
    pad = nb * CHAIN - n
    if pad:                                    # identity quaternions after the chain's end
        eye = np.broadcast_to([0.0, 0.0, 0.0, 1.0], x.shape[:ax] + (pad, 4))
        x = np.concatenate([x, eye], axis=ax)
    # (CHAIN,) + lead + (nb,) + item, contiguous: step k of every block is one array.
    x = np.ascontiguousarray(np.moveaxis(x.reshape(x.shape[:ax] + (nb, CHAIN) + x.shape[ax + 1:]), ax + 1, 0))
    for k in range(1, CHAIN):
        x[k] = mul(x[k - 1], x[k])
    total = x[CHAIN - 1]                       # lead + (nb,) + item: each block's product
    before = np.empty_like(total)
    sel = (slice(None),) * ax
    carry = out[lead + (par,)]
    for b in range(nb):
        before[sel + (b,)] = carry
        carry = mul(carry, total[sel + (b,)])
    x = mul(before[None], x)
    x = np.moveaxis(x, 0, ax + 1).reshape(x.shape[1:ax + 1] + (nb * CHAIN,) + x.shape[ax + 2:])
    out[lead + (idx,)] = np.take(x, np.arange(n), axis=ax)


@functools.lru_cache(maxsize=64)
def _levels(parents_bytes: bytes) -> list:
    """(joints, their parents) at each depth below the roots, for :func:`tree_products`; a
    level of one joint as plain ints (a view, not a copy, on a long chain), and a run of
    more than ``CHAIN`` such levels, each the parent of the next, as ((joints...), parent)."""
    parents = np.frombuffer(parents_bytes, dtype=np.int64)
    depth = np.zeros(len(parents), dtype=np.int64)
    for j, p in enumerate(parents.tolist()):
        if p >= 0:
            depth[j] = depth[p] + 1
    order = np.argsort(depth, kind="stable")
    out = []
    for idx in np.split(order, np.cumsum(np.bincount(depth))[:-1])[1:]:
        out.append((int(idx[0]), int(parents[idx[0]])) if len(idx) == 1 else (idx, parents[idx]))
    merged, run = [], []
    for level in out + [None]:
        if level is not None and isinstance(level[0], int) and (not run or level[1] == run[-1][0]):
            run.append(level)
            continue
        if len(run) > CHAIN:
            merged.append((tuple(j for j, _ in run), run[0][1]))
        else:
            merged += run
        run = []
        if level is not None:
            if isinstance(level[0], int):
                run = [level]
            else:
                merged.append(level)
    return merged


def skinning_matrices(skeleton: Skeleton, G: np.ndarray) -> np.ndarray:
    """(..., J, 4, 4) joint matrices ``G @ inv(bind)`` that map bind space to posed space."""
    return G @ invert_affine(skeleton.bind_matrices)


def lbs(positions: np.ndarray, skin: Skin, M: np.ndarray) -> np.ndarray:
    """Linear blend skinning.

    Parameters
    ----------
    positions : (V, 3) bind-space positions
    skin : Skin with (V, K) joints and weights
    M : (J, 4, 4) skinning matrices

    Returns
    -------
    (V, 3) posed positions.
    """
    out = np.empty((len(positions), 3))
    # In blocks of vertices: the (V, K, 4, 4) gather of a whole dense mesh was the largest
    # allocation of a mix (issue 17: 240 MB at 460k vertices). Every vertex's sums are the
    # same whatever the block, so the result is too.
    for a in range(0, len(positions), VERTEX_BLOCK):
        b = slice(a, a + VERTEX_BLOCK)
        blend = np.einsum("vk,vkij->vij", skin.weights[b], M[skin.joints[b]])
        out[b] = np.einsum("vij,vj->vi", blend[:, :3, :3], positions[b]) + blend[:, :3, 3]
    return out


VERTEX_BLOCK = 32_768      # vertices per block in lbs, dqs and deform_mesh (about 17 MB gathers)


def weight_matrix(skin: Skin, n_joints: int):
    """(V, J) sparse skin weights of ``skin`` for :func:`lbs_many` (build it once where one
    set of vertices is posed in many calls)."""
    import scipy.sparse as sp
    V, K = skin.joints.shape
    return sp.csr_matrix((skin.weights.ravel(), (np.repeat(np.arange(V), K), skin.joints.ravel())), shape=(V, n_joints))


def lbs_many(positions: np.ndarray, skin: Skin, M: np.ndarray, W=None) -> np.ndarray:
    """Linear blend skinning at N poses at once: (N, V, 3) from (V, 3) bind-space positions and
    (N, J, 4, 4) skinning matrices.

    One sparse product of the (V, J) weights with every pose's 3 x 4 matrices (issue 17:
    the report poses tens of thousands of vertices at many times); no (V, K, 4, 4) gather.
    The sums run in another order than :func:`lbs`'s, so the last bits can differ: for
    measurements, not for what is written. ``W``: :func:`weight_matrix` of ``skin``, when
    already built.
    """
    V = len(skin.joints)
    N, J = M.shape[:2]
    W = weight_matrix(skin, J) if W is None else W
    out = np.empty((N, V, 3))
    # A few poses at a time: the blended matrices of all of them at once were the report's
    # largest allocation on a dense mesh (V x N x 12 numbers). Each pose's sums are the same
    # whatever the batch, so the result is too.
    step = max(1, LBS_BATCH // max(V, 1))
    for a in range(0, N, step):
        n = min(step, N - a)
        B = np.asarray(W @ np.ascontiguousarray(M[a:a + n, :, :3, :].transpose(1, 0, 2, 3)).reshape(J, n * 12))
        B = B.reshape(V, n, 3, 4)
        out[a:a + n] = np.einsum("vnij,vj->nvi", B[..., :3], positions)
        out[a:a + n] += B[..., 3].transpose(1, 0, 2)
    return out


LBS_BATCH = 200_000        # vertices x poses per sparse product in lbs_many (about 20 MB)


def dual_quaternions(M: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Dual quaternion and stretch of each skinning matrix, as DQS blends them.

    The upper 3x3 block splits as ``A = R @ U`` (polar decomposition), so the scale / shear
    ``U`` applies in bind space before the rigid part, as in Kavan et al. 2007, section 4.

    Parameters
    ----------
    M : (J, 4, 4) affine skinning matrices

    Returns
    -------
    qr : (J, 4) unit rotation quaternions of ``R``, (x, y, z, w)
    qd : (J, 4) dual parts, ``0.5 * t * qr`` with ``t`` the translation as a pure quaternion
    stretch : (J, 3, 3) ``U``, applied to bind-space positions before the rotation
    """
    A = M[:, :3, :3]
    u, _, vt = np.linalg.svd(A)
    rot = u @ vt
    flip = np.linalg.det(rot) < 0
    if flip.any():   # a reflection: keep a proper rotation, push the sign into the stretch
        u[flip, :, -1] *= -1
        rot = u @ vt
    stretch = np.swapaxes(rot, -1, -2) @ A
    qr = matrix_to_quat(rot)
    t = np.concatenate([M[:, :3, 3], np.zeros((M.shape[0], 1))], axis=1)
    qd = 0.5 * quat_mul(t, qr)
    return qr, qd, stretch


def dqs(positions: np.ndarray, skin: Skin, M: np.ndarray) -> np.ndarray:
    """Dual quaternion skinning with the antipodality fix.

    Parameters and returns as :func:`lbs`. Each influence's quaternion is flipped into
    the hemisphere of the vertex's strongest influence before blending, so blends never
    take the long way round.
    """
    qr, qd, stretch = dual_quaternions(M)
    out = np.empty((len(positions), 3))
    for a in range(0, len(positions), VERTEX_BLOCK):    # blocks: see lbs
        b = slice(a, a + VERTEX_BLOCK)
        j, w = skin.joints[b], skin.weights[b]
        r, d = qr[j], qd[j]                               # (V, K, 4)
        sign = np.where(np.sum(r * r[:, :1], axis=-1) < 0, -1.0, 1.0)
        ww = (w * sign)[..., None]
        br, bd = (ww * r).sum(axis=1), (ww * d).sum(axis=1)
        n = np.linalg.norm(br, axis=1, keepdims=True)
        br, bd = br / n, bd / n
        p = np.einsum("vk,vkij,vj->vi", w, stretch[j], positions[b])
        # rotate p by br, then translate by 2 * bd * conj(br)
        rp = np.einsum("vij,vj->vi", quat_to_matrix(br), p)
        conj = br * np.array([-1.0, -1.0, -1.0, 1.0])
        out[b] = rp + 2.0 * quat_mul(bd, conj)[:, :3]
    return out


def deform_mesh(mesh: Mesh, skin: Skin, M: np.ndarray, method: str = "lbs") -> Mesh:
    """A copy of ``mesh`` deformed by per-joint matrices M (J, 4, 4): positions by LBS or
    DQS, normals by the inverse transpose of each vertex's blended linear part, morph-target
    offsets (and their normals) by that linear part, so they stay valid in the new shape."""
    lin = np.empty((mesh.n_vertices, 3, 3))
    for a in range(0, mesh.n_vertices, VERTEX_BLOCK):   # blocks: see lbs
        b = slice(a, a + VERTEX_BLOCK)
        lin[b] = np.einsum("vk,vkab->vab", skin.weights[b], M[skin.joints[b], :3, :3])
    inv_t = np.linalg.inv(lin).transpose(0, 2, 1)

    def normals(n):
        if n is None:
            return None
        n = np.einsum("vab,vb->va", inv_t, n)
        return n / np.maximum(np.linalg.norm(n, axis=1, keepdims=True), 1e-20)

    out = dataclasses.replace(mesh)
    out.positions = (lbs if method == "lbs" else dqs)(mesh.positions, skin, M)
    out.normals = normals(mesh.normals)
    out.morph_targets = [dataclasses.replace(t, positions=np.einsum("vab,vb->va", lin, t.positions),
                                             normals=normals(t.normals)) for t in mesh.morph_targets]
    return out


def morph_weights(model: Model, clip: Clip | None, time: float) -> np.ndarray:
    """(M,) morph-target weights at ``time`` (defaults where the clip has no track)."""
    w = np.array([t.weight for t in model.mesh.morph_targets], dtype=np.float64)
    if clip is not None:
        for tr in clip.morph_tracks:
            w[tr.targets] = sample_track(tr, [time])[0]
    return w


def poses(model: Model, clip: Clip | str | None, times, method: str = "lbs", vertices=None,
          batched: bool = False, W=None) -> np.ndarray:
    """Posed positions (N, V', 3) of ``model`` at every one of ``times`` (N,).

    The clip is sampled once for all times (one call per track, not per track and time);
    ``vertices`` (V',) restricts the output to those vertices. ``clip`` None poses the rest
    pose. Morph targets are applied in bind space before skinning; ``method`` is ``"lbs"``
    or ``"dqs"``. ``batched``: LBS of all times at once (:func:`lbs_many`), where no morph
    target is weighted, for measurements (``W``: the :func:`weight_matrix` of those
    vertices, when already built).
    """
    if method not in ("lbs", "dqs"):
        raise ValueError(f"unknown skinning method {method!r} (lbs or dqs)")
    if isinstance(clip, str):
        clip = model.clip(clip)
    t = np.atleast_1d(np.asarray(times, dtype=np.float64))
    T, R, S = local_poses(model.skeleton, clip, t)
    M = skinning_matrices(model.skeleton, global_transforms(model.skeleton, T, R, S))
    idx = np.arange(model.mesh.n_vertices) if vertices is None else np.asarray(vertices)
    skin = Skin(model.skin.joints[idx], model.skin.weights[idx])
    base = model.mesh.positions[idx]
    targets = np.stack([mt.positions[idx] for mt in model.mesh.morph_targets]) if model.mesh.morph_targets else None
    if batched and method == "lbs" and (targets is None or not any(np.any(morph_weights(model, clip, float(x)))
                                                                   for x in t)):
        return lbs_many(base, skin, M, W)
    out = np.empty((t.size, len(idx), 3))
    for k in range(t.size):
        p = base
        if targets is not None:
            w = morph_weights(model, clip, float(t[k]))
            if np.any(w):
                p = p + np.einsum("m,mvi->vi", w, targets)
        out[k] = lbs(p, skin, M[k]) if method == "lbs" else dqs(p, skin, M[k])
    return out


def pose(model: Model, clip: Clip | str | None = None, time: float = 0.0, method: str = "lbs") -> np.ndarray:
    """Posed vertex positions (V, 3) of ``model`` at ``time`` of ``clip`` (see :func:`poses`)."""
    return poses(model, clip, [time], method)[0]


def rest_bounds(model: Model) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """(lo (3,), hi (3,)) of the rest pose, exactly, and (V, 3) positions to guess the up
    axis from. Where the rest pose is nearly the bind pose (every joint matrix within a
    thousandth of the mesh's size of the identity: float32 bind matrices), only the
    vertices that could reach the bounding box are skinned, and the bind-space positions
    serve the guess: a 900k-vertex file is spared its skinning (``skinmixer info``, the
    plan's and the report's heights)."""
    sk, V = model.skeleton, model.mesh.positions
    M = skinning_matrices(sk, global_transforms(sk, *local_poses(sk, None, [0.0])))[0]
    lo, hi = V.min(axis=0), V.max(axis=0)
    # How far skinning can move a vertex: |(M - I) p| for the worst joint.
    reach = float(np.abs(M[:, :3, :3] - np.eye(3)).sum(axis=2).max(initial=0.0)) * float(np.abs(V).max(initial=0.0)) \
        + float(np.abs(M[:, :3, 3]).max(initial=0.0))
    if model.mesh.morph_targets or reach > 1e-3 * float(np.linalg.norm(hi - lo)):
        rest = pose(model)
        return rest.min(axis=0), rest.max(axis=0), rest
    near = ((V <= lo + 2 * reach) | (V >= hi - 2 * reach)).any(axis=1)
    edge = poses(model, None, [0.0], vertices=np.nonzero(near)[0])[0]
    return edge.min(axis=0), edge.max(axis=0), V
