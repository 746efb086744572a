"""Clip transfer to the output skeleton (paper section 8, first part)."""

import copy

import numpy as np
import pytest

from conftest import ROOT, mixed, mixed_sample
from skinmixer.animation import frame_times, world_aligned_rotations
from skinmixer.pipeline import mix
from skinmixer.model import Clip, Track
from skinmixer.normalize import free_mask
from skinmixer.skinning import local_poses

SAMPLES = ROOT / "sample_assets"


def test_frame_times_cover_the_clip_at_30_fps():
    c = Clip("c", [Track(0, "rotation", np.array([0.1, 1.0]), np.tile([0, 0, 0, 1.0], (2, 1)))])
    t = frame_times(c)
    assert t[0] == pytest.approx(0.1) and t[-1] == pytest.approx(1.0)
    assert np.allclose(np.diff(t)[:-1], 1 / 30)
    single = Clip("s", [Track(0, "rotation", np.array([0.5]), np.array([[0, 0, 0, 1.0]]))])
    assert len(frame_times(single)) == 1


@pytest.fixture(scope="module")
def centaur():
    r = mixed_sample("centaur")
    return r, r.plan


@pytest.fixture(scope="module")
def real_centaur():
    """The issue's centaur: mannequiny's torso on the fox, every clip of both."""
    r = mixed("centaur")
    return r, r.plan


def test_every_clip_is_completed(centaur):
    r, plan = centaur
    names = [c.name for c in r.model.clips]
    assert names == [f"{m}.{c.name}" for m in plan.order for c in plan.models[m].clips]
    for a in r.report["animations"]:
        assert a["frames"] >= 2 and np.isfinite(a["jitter_ratio"]), a


def _assert_own_bones_exact(r, plan):
    """Bones driven by the clip's own model carry exactly its local rotations at every frame,
    and the top of a grafted part (the fused joint) its world-aligned local rotation."""
    for out_clip in r.model.clips:
        src_name, clip_name = out_clip.name.split(".", 1)
        src = plan.models[src_name]
        free = free_mask(src)
        times = out_clip.tracks[0].times
        _, R, _ = local_poses(src.skeleton, src.clip(clip_name), times)
        _, Ro, _ = local_poses(r.model.skeleton, out_clip, times)
        checked = 0
        for k, origins in enumerate(plan.origins):
            p = r.model.skeleton.parents[k]
            mine = [o for o in origins if o.model == src_name]
            if plan.drivers[k] != src_name or p < 0:
                continue
            j = src.skeleton.index(mine[0].joint)
            jp = src.skeleton.parents[j]
            if plan.drivers[p] != src_name:          # the fused joint: world-aligned rotation
                ours = world_aligned_rotations(r.model.skeleton, Ro[:, [k]], [k])[:, 0]
                theirs = world_aligned_rotations(src.skeleton, R[:, [j]], [j])[:, 0]
            elif free[j] and jp >= 0 and free[jp]:
                ours, theirs = Ro[:, k], R[:, j]
            else:
                continue
            dots = np.abs(np.sum(ours * theirs, axis=1))
            assert np.allclose(dots, 1.0, atol=1e-6), (out_clip.name, r.model.skeleton.names[k])
            checked += 1
        assert checked > 5


def test_a_frozen_part_top_fails_the_exactness_check():
    """The check must see the top joint of a grafted part: frozen at identity in every clip
    (the bird's flapping wing roots on the winged humanoid), it fails."""
    r = mixed_sample("winged_humanoid")
    _assert_own_bones_exact(r, r.plan)
    frozen = copy.deepcopy(r)
    sk, drivers = r.model.skeleton, r.plan.drivers
    tops = [k for k in range(sk.n_joints) if sk.parents[k] >= 0 and drivers[k] != drivers[sk.parents[k]]]
    assert tops
    for clip in frozen.model.clips:
        for t in clip.tracks:
            if t.joint in tops and t.path == "rotation":
                t.values = np.tile([0.0, 0, 0, 1], (len(t.times), 1))
    with pytest.raises(AssertionError):
        _assert_own_bones_exact(frozen, r.plan)


def test_own_bones_keep_the_source_local_rotations(centaur):
    _assert_own_bones_exact(*centaur)


@pytest.mark.slow
def test_real_centaur_every_clip_exact_and_smooth(real_centaur):
    """Issue 7's must-show: every fox and mannequiny clip, own bones exact, far field < 1e-5, jitter < 2."""
    r, plan = real_centaur
    names = [c.name for c in r.model.clips]
    assert {"fox.Survey", "fox.Walk", "fox.Run"} <= set(names)
    assert names == [f"{m}.{c.name}" for m in plan.order for c in plan.models[m].clips]
    assert len(names) == 3 + len(plan.models["human"].clips)
    _assert_own_bones_exact(r, plan)
    for a in r.report["animations"]:
        assert a["far_field_error"] < 1e-5, a
        assert a["jitter_ratio"] < 2.0, a


def test_choose_keyframes_finds_the_matching_frames():
    from skinmixer.animation import choose_keyframes
    from skinmixer.transforms import euler_to_quat
    angles = np.stack([np.linspace(0, 90, 20), np.zeros(20), np.zeros(20)], 1)
    g = euler_to_quat(angles)[:, None, :]                      # (20 frames, 1 joint, 4)
    other = euler_to_quat(np.stack([np.zeros(7), np.linspace(0, 40, 7), np.zeros(7)], 1))[:, None, :]
    path, score = choose_keyframes(g[5:15], False, [other, g], [False, False], np.ones(1))
    assert list(path) == list(range(7 + 5, 7 + 15))             # the same motion, frame for frame
    assert np.allclose(score, 1.0, atol=1e-3)      # the window clamps at the clip ends


def test_other_models_bones_are_completed(centaur):
    r, plan = centaur
    clip = r.model.clip("human.wave")
    horse = {k for k, o in enumerate(plan.origins) if all(x.model == "horse" for x in o)}
    moving = [t for t in clip.tracks if t.joint in horse and t.path == "rotation" and np.ptp(t.values, axis=0).max() > 1e-3]
    assert len(moving) >= 3                                    # the horse moves in a human clip
    for a in r.report["animations"]:
        assert a["far_field_error"] < 1e-5


def test_zero_jump_cost_is_the_papers_argmax():
    from skinmixer.animation import choose_keyframes
    rng = np.random.default_rng(3)
    q = rng.normal(size=(60, 3, 4))
    q /= np.linalg.norm(q, axis=2, keepdims=True)
    path0, s0 = choose_keyframes(q[:25], False, [q[25:]], [False], np.ones(3), jump_cost=0.0)
    _, s_all = choose_keyframes(q[:25], False, [q[25:]], [False], np.ones(3), jump_cost=10.0)
    path, s = choose_keyframes(q[:25], False, [q[25:]], [False], np.ones(3))
    assert s0.mean() >= s.mean() >= s_all.mean()             # the cost trades similarity ...
    jumps = [int(np.sum(np.diff(p) != 1)) for p in (path0, path)]
    assert jumps[0] > jumps[1]                                 # ... for fewer jumps


@pytest.mark.slow
def test_recipe_completion_options_reach_the_clips():
    """The recipe's "completion" object reaches the stage: the paper's argmax (no jump cost, no
    crossfade) jitters more than the defaults. On humanoid_tail, the quickest sample mix, with
    the gait and the planting (issue 16) off in both: under the dog's gallop the gait gives the
    humanoid its walk at 1.5x, more active, and so jerkier, than its idle-heavy average."""
    import json
    recipe = json.loads((SAMPLES / "humanoid_tail.mix.json").read_text())
    for spec in recipe["models"].values():
        spec["path"] = str(SAMPLES / spec["path"])
    default = mix(dict(recipe, completion={"gait": 0, "plant": 0}))
    argmax = mix(dict(recipe, completion={"gait": 0, "plant": 0, "jump_cost": 0, "crossfade": 0}))
    j_default = np.mean([a["jitter_ratio"] for a in default.report["animations"]])
    j_argmax = np.mean([a["jitter_ratio"] for a in argmax.report["animations"]])
    assert j_argmax > j_default


def _z(theta):
    """(n, 1, 4) quaternions turning about z by each angle (radians)."""
    t = np.asarray(theta, dtype=float)
    return np.stack([np.zeros_like(t), np.zeros_like(t), np.sin(t / 2), np.cos(t / 2)], axis=-1)[:, None]


def test_the_last_frame_of_a_clip_is_no_free_parking():
    """Issue 15: a non-looping candidate ending on the best pose used to be held for ever
    (its next frame was itself, so holding cost nothing); now holding costs a jump, and a
    looping candidate almost as good is followed instead."""
    from skinmixer.animation import choose_keyframes
    target = _z(np.zeros(30))
    ending = _z([0.8, 0.6, 0.4, 0.2, 0.0])                       # does not loop, ends exactly on target
    looping = _z(0.05 * np.sin(2 * np.pi * np.arange(10) / 10))   # loops, never quite on target
    path, _ = choose_keyframes(target, True, [ending, looping], [False, True], np.ones(1), window=(0.0, 0.0),
                               jump_cost=0.2)
    held = max(len(run) for run in np.split(path, np.nonzero(np.diff(path))[0] + 1))
    assert held <= 2, path
    assert (path >= 5).mean() > 0.8, path                         # the looping clip plays


@pytest.mark.slow
def test_translation_keyed_joints_are_completed():
    """cyberpunk_Character moves its feet (IK targets off the root) by translation keys: in
    the platformer's clips its legs are completed, feet included, so the lower leg stays as
    long as in its own clips (before: the feet stayed at rest and the boots became stilts)."""
    from conftest import ASSETS, asset
    from real_mixes import GAME_MIXES
    from skinmixer.skinning import global_transforms
    models, actions = GAME_MIXES["game_arm_swap"]
    asset("quaternius/cyberpunk_Character")
    clip = "plat:CharacterArmature|Run"
    r = mix({"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
             "animations": [clip], "name": "t"})
    out = r.model
    foot, knee = out.skeleton.index("Foot.L"), out.skeleton.index("LowerLeg.L")
    c = out.clips[0]
    assert any(t.joint == foot and t.path == "translation" for t in c.tracks)
    G = global_transforms(out.skeleton, *local_poses(out.skeleton, c, c.tracks[0].times))
    span = np.linalg.norm(G[:, foot, :3, 3] - G[:, knee, :3, 3], axis=1)
    cyber = r.plan.models["cyber"]
    own = []
    for cc in cyber.clips:
        t = frame_times(cc)
        Gs = global_transforms(cyber.skeleton, *local_poses(cyber.skeleton, cc, t))
        own.append(np.linalg.norm(Gs[:, cyber.skeleton.index("Foot.L"), :3, 3]
                                  - Gs[:, cyber.skeleton.index("LowerLeg.L"), :3, 3], axis=1))
    own = np.concatenate(own)
    # A cross-fade blends the knee's turn and the foot target's offset apart, so the span may
    # dip under its own clips' shortest (14 % in this Run with the mean-pose frames of
    # 2026-12-23); no stilts, and the skin stretches no more than issue 15's bound allows.
    assert span.max() <= 1.05 * own.max() and span.min() >= 0.85 * own.min(), (span.min(), span.max(), own.min(), own.max())
    rep = r.report["animations"][0]
    assert rep["far_field_error"] < 1e-5 and rep["frozen_fraction"] < 0.5
    assert rep["mesh_stretch"] <= max(1.1, rep["source_mesh_stretch"] + 0.05), rep


@pytest.mark.slow
def test_a_short_clip_weighs_the_activity_it_plays():
    """An 8-frame jump of the human under a fox's head (anthro_fox): candidate frames are judged
    by their motion over the frames the clip lasts, not over the next 15. Before, frame 73 of
    the fox's Survey counted as active for the motion starting at frame 81, and the head was
    held still through the whole jump."""
    from conftest import ASSETS, asset
    from real_mixes import ALL_MIXES
    models, actions = ALL_MIXES["anthro_fox"]
    asset("fox")
    r = mix({"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
             "animations": ["human:air_jump_root.001"], "name": "t"})
    (a,) = r.report["animations"]
    assert a["frames"] <= 10 and a["driver_activity"] > 1
    assert a["frozen_fraction"] < 0.6 and a["activity_ratio"] > 0.1, a


def test_a_dead_still_candidate_costs_under_a_still_driver():
    """Two candidate clips that match the target alike, one held dead still, one breathing
    (0.3 degrees a frame): under a still driver the paper's score takes either; the frozen
    cost takes the breathing one (issue 15: a T-rex head held still through every idle)."""
    from skinmixer.animation import choose_keyframes
    target = _z(np.zeros(12))
    still = _z(np.zeros(12))
    breathe = _z(np.radians(0.3) * np.arange(12))
    cands = [still, breathe]
    drive = np.zeros(12)                                   # the driver barely moves
    part = np.zeros(24)
    frozen = np.r_[np.ones(12, dtype=bool), np.zeros(12, dtype=bool)]
    plain, _ = choose_keyframes(target, False, cands, [False, False], np.ones(1))
    assert (plain < 12).all()                              # the exact match: the still clip
    path, _ = choose_keyframes(target, False, cands, [False, False], np.ones(1), activity=(drive, part, frozen, 0.2))
    assert (path >= 12).all(), path


def test_poses_are_compared_as_turns_from_each_rigs_mean_pose():
    """Two rigs of different rest conventions: one holds its arm at 90 degrees from its rest
    in every frame (its rest is a T-pose, it idles arms down), the other idles at its rest. As
    turns from each model's mean pose their idles are alike; as turns from rest they are not."""
    from skinmixer.animation import mean_rotations, turned_from
    down = _z(np.full(20, np.pi / 2))[:, 0]                 # (20, 4): the T-pose rig's idle arm
    sway = _z(0.05 * np.sin(np.arange(20) / 3.0))[:, 0]     # the A-pose rig's, near its rest
    a = turned_from(np.stack([down], axis=1), mean_rotations([np.stack([down], axis=1)], 1))
    b = turned_from(np.stack([sway], axis=1), mean_rotations([np.stack([sway], axis=1)], 1))
    assert np.abs(np.sum(a * b, axis=-1)).min() > 0.99      # alike, once centred
    assert np.abs(np.sum(down * sway, axis=-1)).max() < 0.75
    assert np.allclose(mean_rotations([], 3), [[0, 0, 0, 1.0]] * 3)


@pytest.mark.slow
def test_a_completed_head_breathes_with_the_idles_it_rides():
    """trex_head: the T-rex head on the cyberpunk was held dead still through every idle of
    the human (frozen_fraction 1.0 against its source's 0.57); issue 15's bound is the
    source's + 0.1."""
    from conftest import ASSETS, asset
    from real_mixes import ALL_MIXES
    models, actions = ALL_MIXES["trex_head"]
    asset("quaternius/Trex")
    idles = ["hum:CharacterArmature|Idle_Neutral", "hum:CharacterArmature|Idle_Sword", "hum:CharacterArmature|Wave"]
    r = mix({"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
             "animations": idles, "name": "t"})
    for a in r.report["animations"]:
        assert a["frozen_fraction"] <= a["source_frozen_fraction"] + 0.1, a
        assert a["angular_jitter_ratio"] <= 2 and a["local_jitter_ratio"] <= 2 and a["far_field_error"] < 1e-5, a


@pytest.mark.slow
def test_a_robot_idle_gets_a_standing_human_body():
    """robot_arm (a robot's arm on mannequiny) under the robot's Idle, with
    ``completion.mean_pose`` 1 (the default): the human body is completed from mannequiny's
    idle, not from the first frames of its landing replayed every 6 frames (the robot's T-pose
    rest against the human's A-pose), so its legs stand. With poses from rest (0) they slide."""
    from conftest import real_mix
    recipe = dict(real_mix("robot_arm"), animations=["robot:Idle"])
    (a,) = mix(recipe).report["animations"]
    (b,) = mix(dict(recipe, completion={"mean_pose": 0.0})).report["animations"]
    assert abs(a["foot_slide"]) <= 0.1 < abs(b["foot_slide"]), (a, b)
