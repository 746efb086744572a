"""Secondary motion of completed parts: a damped spring driven by the host's acceleration
(issue 15; recipe ``completion.secondary``).

A part whose model has no clip that fits its new body (a tail, wings, ears on a humanoid)
plays keyframes that hardly follow how the body moves. With ``secondary`` > 0, every joint of
a completed part that has a child in the part lags behind the part's host (the joint it
hangs from) like a jiggle bone: its bone tip feels the inertial force -a of the host's
acceleration (not of the part's own keyframed motion), and a deflection
(a rotation vector, world axes) obeys

    phi'' = -w^2 phi - 2 z w phi' + gain * (b x -a) / |b|^2

with w = 2 pi ``FREQUENCY``, z = ``DAMPING``, b the bone to the joint's children (their
mean) and gain the recipe's value; each deflection is clamped to ``LIMIT`` and turns its
joint about its own position, on top of the completed keyframes. A still host leaves the
clip exactly as it was. The integration runs over frames (semi-implicit Euler), vectorized
over joints; only completed joints change, so the far field is untouched.
"""

from __future__ import annotations

import numpy as np

from .model import Clip
from .skinning import global_transforms, local_poses
from .transforms import matrix_to_quat, quat_conj, quat_mul, quat_normalize, rotvec_to_quat

FREQUENCY = 2.0            # Hz: the spring's natural frequency
DAMPING = 0.35             # damping ratio
LIMIT = np.radians(30.0)   # the largest deflection


def add_secondary(skeleton, clip: Clip, completed: np.ndarray, gain: float) -> int:
    """Add spring deflections to the completed joints of one output clip, in place.

    Parameters
    ----------
    skeleton : the output skeleton; clip : one of its clips, every track on the same times
    completed : (J,) bool joints the clip completes
    gain : the spring's response to the pivot's acceleration (0: none)

    Returns
    -------
    The number of joints that swing.
    """
    rot = {tr.joint: tr for tr in clip.tracks if tr.path == "rotation"}
    if gain <= 0 or not rot:
        return 0
    times = next(iter(rot.values())).times
    if len(times) < 3 or any(len(tr.times) != len(times) or tr.interpolation == "CUBICSPLINE" for tr in clip.tracks):
        return 0
    par = skeleton.parents
    # Joints that swing: completed, with a completed child, and a parent (their pivot moves).
    child_of = {}
    for c in range(skeleton.n_joints):
        p = par[c]
        if p >= 0 and completed[c] and completed[p]:
            child_of.setdefault(int(p), []).append(c)
    swing = np.array(sorted(j for j in child_of if par[j] >= 0 and j in rot), dtype=np.int64)
    if not len(swing):
        return 0
    # Each part hangs from a host joint (its top's parent): the body whose motion it follows.
    host = np.empty(len(swing), dtype=np.int64)
    for i, j in enumerate(swing):
        top = int(j)
        while par[top] >= 0 and completed[par[top]]:
            top = int(par[top])
        host[i] = par[top] if par[top] >= 0 else top
    G = global_transforms(skeleton, *local_poses(skeleton, clip, times))
    P = G[:, :, :3, 3]
    tip = np.stack([P[:, child_of[int(j)]].mean(axis=1) for j in swing], axis=1)     # (T, n, 3)
    bone = tip - P[:, swing]
    acc = np.gradient(np.gradient(P[:, host], times, axis=0), times, axis=0)
    drive = gain * np.cross(bone, -acc) / np.maximum(np.sum(bone * bone, axis=-1, keepdims=True), 1e-300)
    w, z = 2 * np.pi * FREQUENCY, DAMPING
    phi = np.zeros((len(times), len(swing), 3))
    vel = np.zeros((len(swing), 3))
    for t in range(1, len(times)):
        dt = times[t] - times[t - 1]
        vel = vel + dt * (drive[t] - w * w * phi[t - 1] - 2 * z * w * vel)
        phi[t] = phi[t - 1] + dt * vel
        size = np.linalg.norm(phi[t], axis=-1, keepdims=True)
        phi[t] *= np.minimum(1.0, LIMIT / np.maximum(size, 1e-300))
    if np.abs(phi).max() < 1e-9:
        return 0            # a still host (up to the rounding of the differences): nothing to add
    # The deflection turns each joint about its position, in world axes, composed into its
    # local rotation through its parent's world rotation (scale taken out).
    a = G[:, par[swing], :3, :3]
    qp = matrix_to_quat(a / np.linalg.norm(a, axis=-2, keepdims=True))                # (T, n, 4)
    turn = rotvec_to_quat(phi)
    for i, j in enumerate(swing):
        tr = rot[int(j)]
        r = quat_mul(quat_conj(qp[:, i]), quat_mul(turn[:, i], quat_mul(qp[:, i], tr.values)))
        rot[int(j)].values = quat_normalize(r)
    return len(swing)

