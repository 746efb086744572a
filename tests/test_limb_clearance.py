"""Limb clearance: a limb swung through another part turns out of it at its root (issue 16;
skinmixer/limb_clearance.py)."""

import numpy as np
import pytest

from shapes import sphere
from skinmixer.limb_clearance import clear_limbs, limb_roots
from skinmixer.metrics.intersection import frame_shares, intersection_parts, sampled_times
from skinmixer.model import Clip, Materials, Mesh, Model, Skeleton, Skin, Track


def _skeleton(names, parents, offsets) -> Skeleton:
    """Joints with rest translations ``offsets`` (J, 3), no rotation; binds are their rest globals."""
    parents = np.array(parents, dtype=np.int64)
    t = np.array(offsets, dtype=np.float64)
    glob = t.copy()
    for k, p in enumerate(parents):
        if p >= 0:
            glob[k] += glob[p]
    bind = np.tile(np.eye(4), (len(names), 1, 1))
    bind[:, :3, 3] = glob
    return Skeleton(list(names), parents, t, np.tile([0, 0, 0, 1.0], (len(names), 1)), np.ones((len(names), 3)), bind)


def _arm_swings_into_body(name: str = "b.swing", degrees: float = 70.0):
    """A unit ball (part a, on joint ``body``) and a small ball on an arm (part b: ``arm`` at
    1.4 above the body, ``hand`` 1.2 along x from it); the clip swings the arm down by
    ``degrees`` about z, which buries the small ball in the body."""
    sk = _skeleton(["root", "body", "arm", "hand"], [-1, 0, 1, 2], [[0, 0, 0], [0, 0, 0], [0, 1.4, 0], [1.2, 0, 0]])
    V, F = sphere(0.15)
    small = 0.4 * V + [1.2, 1.4, 0]
    pos = np.vstack([V, small])
    tri = np.vstack([F, F + len(V)])
    joints = np.zeros((len(pos), 4), dtype=np.int64)
    joints[: len(V), 0], joints[len(V):, 0] = 1, 3
    weights = np.zeros((len(pos), 4))
    weights[:, 0] = 1.0
    times = np.linspace(0, 1, 31)
    half = np.radians(-degrees) * times / 2
    q = np.stack([0 * half, 0 * half, np.sin(half), np.cos(half)], axis=1)
    clip = Clip(name, [Track(2, "rotation", times, q)])
    m = Model("arm", Mesh(pos, tri, -np.ones(len(tri), dtype=np.int64)), sk, Skin(joints, weights), [clip], Materials())
    return m, np.repeat([0, 1], len(F)), np.array([0, 0, 1, 1])


DRIVERS = ["a", "a", "a", "a"]      # the clip "b.swing" completes every joint, the arm too


def test_own_limbs_turn_where_allowed():
    m, fm, owner = _arm_swings_into_body()
    done = clear_limbs(m, fm, limb_roots(m.skeleton, owner), ["a", "a", "b", "b"], 45.0, own_deg=45.0)
    assert done.turns["b.swing"]["joints"] == ["arm"]


def test_limbs_are_chains_from_where_the_body_branches():
    names = ["root", "hips", "spine", "neck", "head", "clavicle.l", "upperarm.l", "lowerarm.l", "hand.l",
             "index_01.l", "thumb_01.l", "clavicle.r", "upperarm.r", "thigh.l", "calf.l", "tail_01", "tail_02"]
    parents = [-1, 0, 1, 2, 3, 2, 5, 6, 7, 8, 8, 2, 11, 1, 13, 1, 15]
    sk = _skeleton(names, parents, np.tile([0, 0.1, 0], (len(names), 1)))
    roots = dict(zip(names, limb_roots(sk, np.zeros(len(names), dtype=np.int64))))
    # The arm turns at the upper arm (the clavicle hands it on), fingers and all.
    for j in ("upperarm.l", "lowerarm.l", "hand.l", "index_01.l", "thumb_01.l"):
        assert roots[j] == names.index("upperarm.l"), j
    assert roots["tail_02"] == names.index("tail_01")
    # Legs are planting's; the spine and the root carry everything; a neck that carries the
    # head alone is a limb with it.
    assert roots["thigh.l"] == roots["calf.l"] == roots["spine"] == roots["root"] == roots["hips"] == -1
    assert roots["neck"] == roots["head"] == names.index("neck")
    # A fused joint is no limb's, and what hangs from it starts one.
    owner = np.zeros(len(names), dtype=np.int64)
    owner[names.index("neck")] = -1
    roots = dict(zip(names, limb_roots(sk, owner)))
    assert roots["neck"] == -1 and roots["head"] == names.index("head")


def test_an_arm_swung_into_the_body_is_turned_out_of_it():
    m, fm, owner = _arm_swings_into_body()
    parts = intersection_parts(m, fm)
    clip = m.clips[0]
    before = frame_shares(m, clip, parts, sampled_times(clip))
    assert before.max() > 0.2
    done = clear_limbs(m, fm, limb_roots(m.skeleton, owner), DRIVERS, 45.0)
    turn = done.turns["b.swing"]
    assert turn["joints"] == ["arm"] and 0 < turn["deg"] <= 45.0
    after = frame_shares(m, clip, parts, sampled_times(clip))
    assert after.max() < 0.5 * before.max(), (before.max(), after.max())
    assert np.all(after[before <= 0.01] <= 0.01)            # frames that were clear stay clear
    # The figure handed to the report is the report's own measure of the clip as it ends.
    assert done.shares["b.swing"] == pytest.approx(after.max(), abs=1e-12)


def test_no_bound_no_limb_or_nothing_inside_changes_nothing():
    m, fm, owner = _arm_swings_into_body()
    values = [t.values.copy() for t in m.clips[0].tracks]
    roots = limb_roots(m.skeleton, owner)
    assert clear_limbs(m, fm, roots, DRIVERS, 0.0).turns == {}
    assert clear_limbs(m, fm, -np.ones_like(roots), DRIVERS, 45.0).turns == {}
    # The clip's own limbs turn only where the recipe allows them.
    m.clips[0].name = "b.swing"
    assert clear_limbs(m, fm, roots, ["a", "a", "b", "b"], 45.0).turns == {}
    assert all(np.array_equal(v, t.values) for v, t in zip(values, m.clips[0].tracks))
    m, fm, owner = _arm_swings_into_body(degrees=10.0)        # stays above the body
    done = clear_limbs(m, fm, limb_roots(m.skeleton, owner), DRIVERS, 45.0)
    assert done.turns == {} and done.shares["b.swing"] == 0.0


def test_short_cubic_or_empty_clips_are_left_alone():
    """A one-frame clip is measured (here the ball sits wholly inside); a cubic-spline one and a clip
    with no tracks are skipped without a figure (the report then measures them itself)."""
    m, fm, owner = _arm_swings_into_body()
    tr = m.clips[0].tracks[0]
    one = Clip("a.one", [Track(2, "rotation", tr.times[-1:], tr.values[-1:])])
    cubic = Clip("a.cubic", [Track(2, "rotation", tr.times, np.repeat(tr.values, 3, axis=0), "CUBICSPLINE")])
    m.clips = [one, cubic, Clip("a.none", [])]
    done = clear_limbs(m, fm, limb_roots(m.skeleton, owner), DRIVERS, 45.0)
    assert set(done.shares) == {"a.one"} and done.shares["a.one"] > 0.2
    assert np.array_equal(cubic.tracks[0].values, np.repeat(tr.values, 3, axis=0))


def _recipe(name: str, clips: list[str]) -> dict:
    """One of tests/real_mixes.py ALL_MIXES with ``clips``; skips without the real assets."""
    from conftest import ASSETS, asset
    from real_mixes import ALL_MIXES
    models, actions = ALL_MIXES[name]
    for spec in models.values():
        asset(spec["path"][:-4])
    models = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
    return {"models": models, "actions": actions, "animations": clips, "name": name}


@pytest.mark.slow
@pytest.mark.parametrize("name, clips, options", [
    ("wolf_taur", ["wolf:AnimalArmature|Attack", "wolf:AnimalArmature|Gallop", "wolf:AnimalArmature|Idle_2_HeadLow"], {}),
    ("game_arm_swap", ["cyber:CharacterArmature|Roll"], {}),
    ("centaur", ["human:run_root.001", "human:dash_root.001"], {"own_limb_clearance": 30.0}),
])
def test_real_mixes_clear_limbs_and_keep_their_far_field(name, clips, options):
    """wolf_taur: the completed mech torso's arms hang into the wolf's back in the wolf's
    clips; game_arm_swap: a completed forearm rolls into the body (arm_swap's landing did
    until the bone maps read names, 2026-12-23); the centaur's own hands sink into
    the fox's back (turned only where the recipe allows the clip's own limbs). No clip gets
    worse, the turned joints are named, the far field holds over what still plays its
    source, and the figure reported is what the plain measure finds."""
    from skinmixer.metrics.intersection import self_intersection
    from skinmixer.metrics.mesh import face_provenance
    from skinmixer.pipeline import mix
    result = mix(dict(_recipe(name, clips), completion=options))
    off = mix(dict(_recipe(name, clips), completion={"limb_clearance": 0}))
    off = {a["name"]: a for a in off.report["animations"]}
    m = result.model
    faces = face_provenance(m.mesh.positions, m.mesh.triangles, [result.plan.models[n].mesh for n in result.surface.models])
    parts = intersection_parts(m, faces[0])
    turned = 0
    for a, clip in zip(result.report["animations"], m.clips):
        assert a["far_field_error"] <= 1e-5, a["name"]
        assert a["self_intersection"] <= off[a["name"]]["self_intersection"] + 1e-12, a["name"]
        assert a["self_intersection"] == pytest.approx(self_intersection(m, clip, parts), abs=1e-12)
        if a["cleared_joints"]:
            turned += 1
            assert 0 < a["limb_clearance_deg"] <= 30
    assert turned == len(clips)
    assert sum(a["self_intersection"] for a in result.report["animations"]) < \
        sum(a["self_intersection"] for a in off.values()) - 1e-6
