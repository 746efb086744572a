"""Rigid-transform math over numpy arrays: quaternions (glTF order x, y, z, w), TRS, matrices.

Every function is vectorized over leading dimensions: a quaternion array has shape
``(..., 4)``, a matrix array ``(..., 4, 4)``.
"""

from __future__ import annotations

import numpy as np


def quat_normalize(q: np.ndarray) -> np.ndarray:
    """Unit quaternions. ``q`` : (..., 4); a zero quaternion becomes the identity."""
    q = np.asarray(q, dtype=np.float64)
    n = np.linalg.norm(q, axis=-1, keepdims=True)
    out = np.where(n > 0, q / np.where(n > 0, n, 1.0), 0.0)
    out[..., 3] = np.where(n[..., 0] > 0, out[..., 3], 1.0)
    return out


def quat_mul(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Hamilton product ``a * b`` of (..., 4) xyzw quaternions (apply b, then a)."""
    a = np.asarray(a, dtype=np.float64)
    b = np.asarray(b, dtype=np.float64)
    ax, ay, az, aw = a[..., 0], a[..., 1], a[..., 2], a[..., 3]
    bx, by, bz, bw = b[..., 0], b[..., 1], b[..., 2], b[..., 3]
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    out[..., 0] = aw * bx + ax * bw + ay * bz - az * by
    out[..., 1] = aw * by - ax * bz + ay * bw + az * bx
    out[..., 2] = aw * bz + ax * by - ay * bx + az * bw
    out[..., 3] = aw * bw - ax * bx - ay * by - az * bz
    return out


def quat_conj(q: np.ndarray) -> np.ndarray:
    """Conjugate (inverse of a unit quaternion), (..., 4)."""
    q = np.array(q, dtype=np.float64)
    q[..., :3] *= -1.0
    return q


def rotvec_to_quat(v: np.ndarray) -> np.ndarray:
    """(..., 4) unit quaternions of rotation vectors ``v`` (..., 3): axis times angle, radians."""
    v = np.asarray(v, dtype=np.float64)
    a = np.linalg.norm(v, axis=-1, keepdims=True)
    axis = np.where(a > 1e-12, v / np.maximum(a, 1e-300), 0.0)
    return np.concatenate([axis * np.sin(a / 2), np.cos(a / 2)], axis=-1)


def quat_to_matrix(q: np.ndarray) -> np.ndarray:
    """Rotation matrices (..., 3, 3) of unit quaternions (..., 4)."""
    x, y, z, w = np.moveaxis(np.asarray(q, dtype=np.float64), -1, 0)
    return np.stack(
        [
            np.stack([1 - 2 * (y * y + z * z), 2 * (x * y - z * w), 2 * (x * z + y * w)], -1),
            np.stack([2 * (x * y + z * w), 1 - 2 * (x * x + z * z), 2 * (y * z - x * w)], -1),
            np.stack([2 * (x * z - y * w), 2 * (y * z + x * w), 1 - 2 * (x * x + y * y)], -1),
        ],
        axis=-2,
    )


def matrix_to_quat(r: np.ndarray) -> np.ndarray:
    """Unit quaternions (..., 4) of rotation matrices (..., 3, 3), w >= 0.

    Uses the numerically stable branch on the largest of w, x, y, z.
    """
    r = np.asarray(r, dtype=np.float64)
    shape = r.shape[:-2]
    m = r.reshape(-1, 3, 3)
    tr = m[:, 0, 0] + m[:, 1, 1] + m[:, 2, 2]
    cand = np.stack([tr, m[:, 0, 0], m[:, 1, 1], m[:, 2, 2]], axis=1)
    best = np.argmax(cand, axis=1)
    q = np.empty((m.shape[0], 4))
    # w largest
    s = np.sqrt(np.maximum(1.0 + tr, 1e-300)) * 2
    i = best == 0
    q[i] = np.stack([(m[i, 2, 1] - m[i, 1, 2]) / s[i], (m[i, 0, 2] - m[i, 2, 0]) / s[i],
                     (m[i, 1, 0] - m[i, 0, 1]) / s[i], 0.25 * s[i]], 1)
    for k, (a, b, c) in enumerate([(0, 1, 2), (1, 2, 0), (2, 0, 1)], start=1):
        i = best == k
        s = np.sqrt(np.maximum(1.0 + m[i, a, a] - m[i, b, b] - m[i, c, c], 1e-300)) * 2
        v = np.empty((int(i.sum()), 4))
        v[:, a] = 0.25 * s
        v[:, b] = (m[i, b, a] + m[i, a, b]) / s
        v[:, c] = (m[i, c, a] + m[i, a, c]) / s
        v[:, 3] = (m[i, c, b] - m[i, b, c]) / s
        q[i] = v
    q = quat_normalize(q)
    q *= np.where(q[:, 3:4] < 0, -1.0, 1.0)
    return q.reshape(shape + (4,))


def trs_to_matrix(t: np.ndarray, r: np.ndarray, s: np.ndarray) -> np.ndarray:
    """Matrices T·R·S (..., 4, 4) from translations (..., 3), xyzw rotations (..., 4), scales (..., 3)."""
    t = np.asarray(t, dtype=np.float64)
    rot = quat_to_matrix(r)
    s = np.asarray(s, dtype=np.float64)
    shape = np.broadcast_shapes(t.shape[:-1], rot.shape[:-2], s.shape[:-1])
    m = np.zeros(shape + (4, 4))
    m[..., :3, :3] = rot * s[..., None, :]
    m[..., :3, 3] = t
    m[..., 3, 3] = 1.0
    return m


def decompose_matrix(m: np.ndarray, tol: float = 1e-4):
    """Split affine matrices (..., 4, 4) into translation, rotation, scale.

    Returns ``(t (...,3), r (...,4), s (...,3), ok (...))``; ``ok`` is False where the
    matrix is not T·R·S (shear, projective row, or zero scale) within ``tol`` relative
    error. A negative determinant is carried by a negative x scale.
    """
    m = np.asarray(m, dtype=np.float64)
    t = m[..., :3, 3].copy()
    a = m[..., :3, :3]
    s = np.linalg.norm(a, axis=-2)
    det = np.linalg.det(a)
    s[..., 0] *= np.where(det < 0, -1.0, 1.0)
    safe = np.where(np.abs(s) > 1e-12, s, 1.0)
    rot = a / safe[..., None, :]
    r = matrix_to_quat(rot)
    rebuilt = trs_to_matrix(t, r, s)
    scale = np.maximum(np.abs(m).max(axis=(-1, -2)), 1e-12)
    err = np.abs(rebuilt - m).max(axis=(-1, -2)) / scale
    ok = (err <= tol) & (np.abs(s) > 1e-12).all(axis=-1)
    return t, r, s, ok


def slerp(q0: np.ndarray, q1: np.ndarray, u: np.ndarray) -> np.ndarray:
    """Shortest-path spherical interpolation of unit quaternions (..., 4) at ``u`` (...)."""
    q0 = np.asarray(q0, dtype=np.float64)
    q1 = np.array(q1, dtype=np.float64)
    u = np.asarray(u, dtype=np.float64)[..., None]
    d = np.sum(q0 * q1, axis=-1, keepdims=True)
    q1 = np.where(d < 0, -q1, q1)
    d = np.abs(d)
    theta = np.arccos(np.clip(d, -1.0, 1.0))
    sin = np.sin(theta)
    near = sin < 1e-6
    safe = np.where(near, 1.0, sin)
    w0 = np.where(near, 1.0 - u, np.sin((1.0 - u) * theta) / safe)
    w1 = np.where(near, u, np.sin(u * theta) / safe)
    return quat_normalize(w0 * q0 + w1 * q1)


def invert_affine(m: np.ndarray) -> np.ndarray:
    """Inverse of affine matrices (..., 4, 4) (last row 0, 0, 0, 1).

    A singular one (a joint scaled to zero, which glTF allows: its subtree collapses) gets
    its pseudo-inverse instead of an error; the others are exact inverses.
    """
    m = np.asarray(m, dtype=np.float64)
    out = np.zeros_like(m)
    try:
        inv = np.linalg.inv(m[..., :3, :3])
    except np.linalg.LinAlgError:
        inv = np.linalg.pinv(m[..., :3, :3])
    out[..., :3, :3] = inv
    out[..., :3, 3] = -np.einsum("...ij,...j->...i", inv, m[..., :3, 3])
    out[..., 3, 3] = 1.0
    return out


def euler_to_quat(deg) -> np.ndarray:
    """Quaternions (..., 4) of XYZ Euler angles in degrees (..., 3), x applied first."""
    a = np.radians(np.asarray(deg, dtype=np.float64)) / 2
    z = np.zeros_like(a[..., 0])
    qx = np.stack([np.sin(a[..., 0]), z, z, np.cos(a[..., 0])], -1)
    qy = np.stack([z, np.sin(a[..., 1]), z, np.cos(a[..., 1])], -1)
    qz = np.stack([z, z, np.sin(a[..., 2]), np.cos(a[..., 2])], -1)
    return quat_normalize(quat_mul(qz, quat_mul(qy, qx)))


def continuous_signs(q: np.ndarray) -> np.ndarray:
    """(T, ..., 4) quaternions with signs flipped so that consecutive frames have a
    non-negative dot product (LINEAR interpolation then takes the short way)."""
    d = np.sum(q[1:] * q[:-1], axis=-1, keepdims=True)
    flip = np.cumprod(np.where(d < 0, -1.0, 1.0), axis=0)
    return np.concatenate([q[:1], q[1:] * flip])
