"""Planted feet, gait and travel of completed legs (issue 16; skinmixer/planting.py)."""

import numpy as np
import pytest

from conftest import mixed, mixed_sample, real_mix
from skinmixer.model import Clip, Skeleton, Track
from skinmixer.planting import (BLEND, clean_runs, contact_frames, feet, ground_velocity, lift_above_ground,
                                plant_feet, plant_targets, rest_heights, two_bone_ik, SOFT)
from skinmixer.skinning import global_transforms, local_poses
from skinmixer.transforms import quat_normalize, trs_to_matrix


def _rotate(q, v):
    w, r = q[..., 3:], q[..., :3]
    t = 2.0 * np.cross(r, v)
    return v + w * t + np.cross(r, t)


def test_two_bone_ik_reaches_keeps_lengths_and_plane():
    rng = np.random.default_rng(3)
    T = 200
    A = rng.normal(size=(T, 3))
    B = A + rng.normal(size=(T, 3))
    C = B + rng.normal(size=(T, 3))
    l1, l2 = np.linalg.norm(B - A, axis=1), np.linalg.norm(C - B, axis=1)
    # Reachable targets: at a distance strictly between |l1 - l2| and the soft reach from the hip.
    reach = (1 - SOFT) * (l1 + l2)
    ok = reach > 1.2 * np.abs(l1 - l2)
    A, B, C, l1, l2, reach = A[ok], B[ok], C[ok], l1[ok], l2[ok], reach[ok]
    T = len(A)
    d = np.abs(l1 - l2) + (0.1 + 0.8 * rng.random(T)) * (reach - np.abs(l1 - l2))
    u = rng.normal(size=(T, 3))
    P = A + d[:, None] * u / np.linalg.norm(u, axis=1, keepdims=True)
    R1, R2 = two_bone_ik(A, B, C, P)
    knee = A + _rotate(R1, B - A)
    foot = knee + _rotate(R2, _rotate(R1, C - B))
    assert np.abs(foot - P).max() < 1e-9
    assert np.allclose(np.linalg.norm(knee - A, axis=1), l1) and np.allclose(np.linalg.norm(foot - knee, axis=1), l2)
    # The knee bends to the side it bent to: the new chain's normal points like the old one's.
    n0, n1 = np.cross(C - A, B - A), np.cross(foot - A, knee - A)
    assert (np.sum(n0 * n1, axis=1) > 0).mean() > 0.95
    # Out of reach: the leg stretches towards the target as far as it goes.
    far = A + 3 * (l1 + l2)[:, None] * (P - A) / d[:, None]
    R1, R2 = two_bone_ik(A, B, C, far)
    foot = A + _rotate(R1, B - A) + _rotate(R2, _rotate(R1, C - B))
    to_far = (far - A) / np.linalg.norm(far - A, axis=1, keepdims=True)
    assert np.allclose(np.sum((foot - A) * to_far, axis=1), 0.9999 * (l1 + l2), rtol=1e-6)


def test_two_bone_ik_eases_into_a_straight_leg():
    """A target pulled from 90 % to 110 % of the leg's length: the foot follows, short of it
    past the soft reach, and the knee straightens smoothly (no lock at full reach, then a snap)."""
    A = np.zeros((201, 3))
    B = np.tile([0.0, -0.5, 0.1], (201, 1))
    C = np.tile([0.0, -1.0, 0.0], (201, 1))
    full = 2 * np.linalg.norm(B[0] - A[0])
    P = np.outer(np.linspace(0.9, 1.1, 201) * full, [0, -1.0, 0])
    R1, R2 = two_bone_ik(A, B, C, P)
    knee = A + _rotate(R1, B - A)
    foot = knee + _rotate(R2, _rotate(R1, C - B))
    reached = np.linalg.norm(foot - A, axis=1)
    assert np.allclose(reached[P[:, 1] > -(1 - SOFT) * full], -P[P[:, 1] > -(1 - SOFT) * full, 1])
    assert (np.diff(reached) > 0).all() and reached.max() < full
    bend = np.degrees(np.arccos(np.clip(np.sum(_unit(knee - A) * _unit(foot - knee), axis=1), -1, 1)))
    step = np.abs(np.diff(bend))
    assert step.max() < 4 * np.median(step), (step.max(), np.median(step))


def _unit(v):
    return v / np.linalg.norm(v, axis=-1, keepdims=True)


def test_contact_runs_and_targets():
    h = np.array([0, 0, 0, 1, 1, 0, 1, 0, 0, 0, 0, 1, 1, 1, 1.0])
    P = np.zeros((len(h), 1, 3))
    P[:, 0, 1] = h
    c = contact_frames(P, 0.01)
    assert c[:, 0].tolist() == (h == 0).tolist()
    # A one-frame lift is filled, a one-frame touch-down dropped.
    c2 = clean_runs(np.array([[1, 1, 1, 0, 1, 1, 1, 0, 0, 0, 1, 0, 0, 0, 0]], dtype=bool).T)
    assert c2[:, 0].astype(int).tolist() == [1, 1, 1, 1, 1, 1, 1, 0, 0, 0, 0, 0, 0, 0, 0]
    # A foot sliding at 1 unit/s on a still floor is held where it landed; its floor holds it up.
    times = np.arange(10) / 10.0
    P = np.zeros((10, 1, 3))
    P[:, 0, 0] = times
    P[:, 0, 1] = -0.5
    contact = np.zeros((10, 1), dtype=bool)
    contact[2:8] = True
    out = plant_targets(P, np.zeros((10, 3)), times, contact, np.zeros(3), np.array([0.0]), np.array([10.0]), blend=1)
    assert np.allclose(out[2:8, 0, 0], 0.2) and (out[:, 0, 1] == 0.0).all()
    # Blended in and out over one frame each side, untouched beyond.
    assert out[1, 0, 0] == pytest.approx(0.15) and out[8, 0, 0] == pytest.approx(0.5)
    assert out[0, 0, 0] == 0.0 and out[9, 0, 0] == pytest.approx(0.9)
    # On a treadmill (velocity relative to the root) the planted foot moves with it.
    out = plant_targets(P, np.zeros((10, 3)), times, contact, np.array([-1.0, 0, 0]), np.array([0.0]),
                        np.array([10.0]), blend=1)
    assert np.allclose(out[2:8, 0, 0], 0.2 - (times[2:8] - 0.2))
    # A plant farther than the reach is scaled down to it.
    out = plant_targets(P, np.zeros((10, 3)), times, contact, np.zeros(3), np.array([-1.0]), np.array([0.1]), blend=1)
    moved = np.abs(out[:, 0, 0] - P[:, 0, 0])
    assert 0 < moved.max() <= 0.1 + 1e-12


def _leg(names=("root", "hip.l", "knee.l", "foot.l"), toe: bool = False) -> Skeleton:
    """root - hip (1 up) - knee - foot, each bone 0.6, the knee bent forward at rest (a left
    leg by its names); with ``toe`` a short toe (0.1) under the foot, ahead of it."""
    t = np.array([[0, 0, 0], [0, 1.0, 0], [0, -0.6, 0], [0, -0.6, 0.0]] + ([[0, -0.05, 0.1]] if toe else []))
    ang = np.radians([0, 30, -60, 30] + ([0] if toe else []))
    r = np.stack([np.sin(ang / 2), 0 * ang, 0 * ang, np.cos(ang / 2)], axis=1)
    parents = np.array([-1, 0, 1, 2] + ([3] if toe else []))
    names = list(names) + (["toe.l"] if toe else [])
    n = len(names)
    sk = Skeleton(names, parents, t, r, np.ones((n, 3)), np.zeros((n, 4, 4)))
    sk.bind_matrices = global_transforms(sk, t[None], r[None], np.ones((1, n, 3)))[0]
    return sk


def _swing(sk: Skeleton, T: int = 61):
    """A clip swinging the hip by +-20 degrees about x, the rest held: the foot sweeps an arc."""
    times = np.arange(T) / 30.0
    a = np.radians(30 + 20 * np.sin(2 * np.pi * times))
    hip = quat_normalize(np.stack([np.sin(a / 2), 0 * a, 0 * a, np.cos(a / 2)], axis=1))
    tracks = [Track(1, "rotation", times, hip)]
    tracks += [Track(j, "rotation", times, np.tile(sk.rotations[j], (T, 1))) for j in range(2, sk.n_joints)]
    return Clip("swing", tracks), times


def test_feet_are_sided_chain_ends_and_no_fingers():
    """A leg is named or placed left or right, and so is the joint above its foot: a chain
    end on the midline is a tail (a dolphin's, posed upright, sweeps the floor), a sided end
    on a midline joint a fin (its flukes), and a chain ending in a finger is a hand."""
    assert feet(_leg(), np.arange(4)).tolist() == [3]
    assert feet(_leg(("root", "tail1", "tail2", "tail3")), np.arange(4)).tolist() == []
    assert feet(_leg(("root", "tail1", "tail2", "fluke.l")), np.arange(4)).tolist() == []
    assert feet(_leg(("root", "tail1.l", "tail2.l", "fluke.l")), np.arange(4)).tolist() == [3]
    assert feet(_leg(("root", "palm.l", "ring1.l", "ring2.l")), np.arange(4)).tolist() == []


def test_plant_feet_bends_the_knee_not_the_ankle():
    """A toe under the ankle is the lowest joint, but the two-bone chain is hip - knee -
    ankle: the ankle keeps its world orientation, so the toe rides on it, planted."""
    sk = _leg(toe=True)
    assert feet(sk, np.arange(5)).tolist() == [4]
    clip, times = _swing(sk)
    before = global_transforms(sk, *local_poses(sk, clip, times))
    toe_rot = next(tr for tr in clip.tracks if tr.joint == 4).values.copy()
    assert plant_feet(sk, clip, np.array([4]), np.array([False, True, True, True, True]), np.zeros(3)) == 1
    after = global_transforms(sk, *local_poses(sk, clip, times))
    for a, b, n in ((1, 2, 0.6), (2, 3, 0.6)):
        assert np.allclose(np.linalg.norm(after[:, a, :3, 3] - after[:, b, :3, 3], axis=1), n)
    assert np.allclose(after[:, 3, :3, :3], before[:, 3, :3, :3])                  # the ankle's orientation
    assert np.allclose(after[:, 4, :3, 3] - after[:, 3, :3, 3], before[:, 4, :3, 3] - before[:, 3, :3, 3])
    assert np.array_equal(next(tr for tr in clip.tracks if tr.joint == 4).values, toe_rot)
    assert np.abs(after[:, 4, :3, 3] - before[:, 4, :3, 3]).max() > 0.01              # the toe was planted


def test_plant_feet_holds_the_foot_and_keeps_the_bones():
    sk = _leg()
    clip, times = _swing(sk)
    assert feet(sk, np.arange(4)).tolist() == [3]
    before = global_transforms(sk, *local_poses(sk, clip, times))
    completed = np.array([False, True, True, True])
    assert plant_feet(sk, clip, np.array([3]), completed, np.zeros(3)) == 1
    after = global_transforms(sk, *local_poses(sk, clip, times))
    p0, p1 = before[:, 3, :3, 3], after[:, 3, :3, 3]
    # Bones keep their lengths, the hip stays where it was, the foot never goes below its rest height.
    for a, b in ((1, 2), (2, 3)):
        assert np.allclose(np.linalg.norm(after[:, a, :3, 3] - after[:, b, :3, 3], axis=1), 0.6)
    assert np.allclose(after[:, 1, :3, 3], before[:, 1, :3, 3])
    assert p1[:, 1].min() >= rest_heights(sk)[3] - 1e-6
    # In contact (low in the clip) the foot slides much less than it did.
    c = clean_runs(contact_frames(p0[:, None], 0.01 * np.ptp(rest_heights(sk))))[:, 0]
    inner = c & np.roll(c, 1) & np.roll(c, -1)
    speed = lambda p: np.linalg.norm(np.gradient(p[:, [0, 2]], times, axis=0), axis=1)   # noqa: E731
    assert speed(p1)[inner].mean() < 0.5 * speed(p0)[inner].mean(), (speed(p1)[inner].mean(), speed(p0)[inner].mean())
    # Nothing changes where the feet are not completed, or with the weight 0.
    clip2, _ = _swing(sk)
    assert plant_feet(sk, clip2, np.array([3]), np.array([False, False, True, True]), np.zeros(3)) == 0
    assert plant_feet(sk, clip2, np.array([3]), completed, np.zeros(3), weight=0.0) == 0


def test_ground_velocity_is_the_treadmill_of_a_walk():
    """A foot moved back at 0.5 units/s while low and forward while high: the treadmill is -0.5."""
    sk = _leg()
    T = 61
    times = np.arange(T) / 30.0
    phase = (times % 1.0)
    z = np.where(phase < 0.5, 0.125 - 0.5 * phase, -0.125 + 0.5 * (phase - 0.5))
    y = np.where(phase < 0.5, 0.0, 0.2 * np.sin(2 * np.pi * (phase - 0.5)))
    # The foot joint made a child of the root, moved by translation keys (an IK target).
    sk.parents = np.array([-1, 0, 1, 0])
    sk.translations = sk.translations.copy()
    sk.translations[3] = [0, 0, 0]
    sk.rotations = np.tile([0, 0, 0, 1.0], (4, 1))
    sk.bind_matrices = trs_to_matrix(np.zeros((4, 3)), sk.rotations, np.ones((4, 3)))
    clip = Clip("walk", [Track(3, "translation", times, np.stack([0 * z, y, z], axis=1))])
    v = ground_velocity(sk, clip, times)
    assert v[2] == pytest.approx(-0.5, abs=0.02) and abs(v[0]) < 1e-9 and v[1] == 0.0


def test_a_hoof_on_an_ik_target_lifts_the_whole_body_over_the_floor():
    """An IK-style hoof (a root of its own, moved by translation keys) dipping 0.1 under the
    floor for five frames: every root rises by at least the depth there, never under it,
    smoothly, and nothing moves relative to anything else; far from the dip nothing moves."""
    names = ["body", "leg", "hoof_target"]
    t = np.array([[0, 1.0, 0], [0, -0.5, 0], [0.2, 0.0, 0]])
    r = np.tile([0, 0, 0, 1.0], (3, 1))
    sk = Skeleton(names, np.array([-1, 0, -1]), t, r, np.ones((3, 3)), np.zeros((3, 4, 4)))
    sk.bind_matrices = global_transforms(sk, t[None], r[None], np.ones((1, 3, 3)))[0]
    T = 60
    times = np.arange(T) / 30.0
    hoof = np.tile(t[2], (T, 1))
    hoof[30:35, 1] = -0.1
    body = np.tile(t[0], (T, 1))
    body[:, 2] = np.linspace(0, 1, T)
    clip = Clip("crouch", [Track(0, "translation", times, body.copy()), Track(2, "translation", times, hoof.copy())])
    before = global_transforms(sk, *local_poses(sk, clip, times))
    lift = lift_above_ground(sk, clip, np.array([2]))
    after = global_transforms(sk, *local_poses(sk, clip, times))
    assert lift == pytest.approx(0.1) and after[:, 2, 1, 3].min() >= -1e-12
    up = after[:, :, :3, 3] - before[:, :, :3, 3]
    assert np.allclose(up[:, :, [0, 2]], 0) and np.allclose(up[:, :, 1], up[:, :1, 1])     # one rigid lift
    assert (up[:, 0, 1] >= 0).all() and np.abs(np.diff(up[:, 0, 1])).max() < 0.1 / 3
    assert np.allclose(up[:30 - 2 * BLEND, 0, 1], 0) and np.allclose(up[35 + 2 * BLEND:, 0, 1], 0)
    # Feet over the floor, or the weight 0: nothing to do.
    assert lift_above_ground(sk, clip, np.array([2])) == 0.0
    clip2 = Clip("crouch", [Track(2, "translation", times, hoof.copy())])
    assert lift_above_ground(sk, clip2, np.array([2]), weight=0.0) == 0.0


def test_sample_centaur_legs_stay_above_ground():
    """The sample horse's legs under the human's clips: no foot below its rest height."""
    r = mixed_sample("centaur")
    for a in r.report["animations"]:
        assert a["foot_below_ground"] <= 0.005, a


@pytest.mark.slow
def test_real_centaur_gait_and_ground():
    """Issue 16 on the real centaur: a standing rider gets standing fox legs (the foot slide of
    fight_idle was +0.24 diag/s with the fox's Walk under it while the bone maps read no names
    and poses were compared from rest), a jumping one legs that stride nearer its speed than
    without the gait cost, the IK and the travel (air_jump: 0.44 → 0.29 diag/s), and no fox
    foot goes below 0.5 % of the diagonal under its rest height."""
    r = mixed("centaur")
    a = {x["name"]: x for x in r.report["animations"]}
    for name, x in a.items():
        assert x["foot_below_ground"] <= 0.005, x
    for still in ("human.idle_root.001", "human.fight_idle_root.001", "human.air_land_root.001"):
        assert abs(a[still]["foot_slide"]) <= 0.1, a[still]
    from skinmixer.pipeline import mix
    old = mix(dict(real_mix("centaur"), completion={"gait": 0.0, "plant": 0.0, "travel": 0.0}))
    b = {x["name"]: x for x in old.report["animations"]}
    jump = "human.air_jump_root.001"
    assert abs(a[jump]["foot_slide"]) < abs(b[jump]["foot_slide"]) - 0.1, (a[jump], b[jump])
