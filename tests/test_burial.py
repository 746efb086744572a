"""The frame cost of burying a completed part in the body at rest (issue 16; skinmixer/burial.py)."""

import numpy as np
import pytest

from metrics.test_intersection import _two_balls
from skinmixer.burial import RestBody


def _z(deg):
    a = np.radians(np.asarray(deg, dtype=float))
    return np.stack([0 * a, 0 * a, np.sin(a / 2), np.cos(a / 2)], axis=-1)[:, None]      # (C, 1, 4)


def _hinged_balls():
    """Ball a at the origin; ball b (2.2 along x) hangs from joint 2 at (1.1, 1.1, 0): a turn of
    -90 degrees about z swings b's centre onto a's, +90 swings it away."""
    m, fm = _two_balls(gap=0.2, moves=0.0)
    p = np.array([1.1, 1.1, 0.0])
    m.skeleton.translations = m.skeleton.translations.copy()
    m.skeleton.translations[2] = p
    m.skeleton.bind_matrices = m.skeleton.bind_matrices.copy()
    m.skeleton.bind_matrices[2, :3, 3] = p
    return m, fm


def test_a_pose_that_swings_a_part_into_the_body_costs_its_buried_share():
    m, fm = _hinged_balls()
    body = RestBody(m, fm, ["a", "b"])
    cost = body.cost("b", np.array([2]), _z([0, 90, -30, -60, -90]))
    assert cost[0] == 0 and cost[1] == 0                         # at rest, and swung away
    assert 0 < cost[3] < cost[4] and cost[4] > 0.4, cost         # deeper, more buried (at -90 the spheres coincide)
    assert cost[2] <= cost[3]
    # The other way round: ball a turned about the root stays where it is (no part moves into b).
    assert np.all(body.cost("a", np.array([1]), _z([0, 45])) == 0)


def test_no_other_part_no_cost():
    m, fm = _hinged_balls()
    assert RestBody(m, np.zeros_like(fm), ["a", "b"]).cost("a", np.array([1]), _z([0])) is None


@pytest.mark.slow
def test_the_wolf_taur_torso_stays_out_of_the_wolf():
    """The mech's torso on a wolf (wolf_taur) in the wolf's Attack: completed from the mech's
    clips, it had its arms and belly in the wolf's back (4 % of its area); with the frame cost
    the completion picks poses that stay out (under 2 %). (The wolf's Walk, Idle,
    Idle_2_HeadLow and Death were such clips under earlier frame choices: with the bone maps
    that read names and the mean-pose score they stay under 2 % without the cost.)"""
    from conftest import ASSETS, asset
    from real_mixes import GAME_MIXES
    from skinmixer.pipeline import mix
    models, actions = GAME_MIXES["wolf_taur"]
    asset("quaternius/Wolf")
    recipe = {"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
              "animations": ["wolf:AnimalArmature|Attack"], "name": "t"}
    # The frame cost alone: the limb clearance, which turns what is left, is off on both sides.
    on = {a["name"]: a for a in mix(dict(recipe, completion={"limb_clearance": 0.0})).report["animations"]}
    off = {a["name"]: a for a in mix(dict(recipe, completion={"burial": 0.0, "limb_clearance": 0.0})).report["animations"]}
    for name in on:
        assert off[name]["self_intersection"] > 0.03 and on[name]["self_intersection"] < 0.02, (off[name], on[name])


def test_the_body_as_the_clip_poses_it_costs_where_it_swings_into_the_part():
    """posed_cost: ball a (completed, joints root and 1) against ball b posed by the clip at
    three frames (joint 2, b's hinge, turned 0, +90 and -75 degrees): nothing at rest or swung
    away, a share of a's area where the clip swings b into it."""
    from skinmixer.transforms import trs_to_matrix
    m, fm = _hinged_balls()
    body = RestBody(m, fm, ["a", "b"])
    sk = m.skeleton
    R = np.broadcast_to(sk.rotations, (3, 3, 4)).copy()
    R[:, 2] = _z([0, 90, -75])[:, 0]
    L = trs_to_matrix(np.broadcast_to(sk.translations, (3, 3, 3)), R, np.broadcast_to(sk.scales, (3, 3, 3)))
    cost = body.posed_cost("a", np.array([1]), _z([0, 0]), L, frame=2)
    assert cost.shape == (3, 2) and np.all(cost[:2] == 0) and np.all(cost[2] > 0.1), cost
    assert body.posed_cost("a", np.array([1]), _z([0]), L, frame=0) is None      # a root: no frame


@pytest.mark.slow
def test_the_tail_stays_out_of_the_stride_that_passes_it():
    """The tail mix (the fox's tail on cesium_man) in the fox's Survey: the man is completed
    from his walk while the fox's clip lowers the tail, and his left leg swung back through it
    (26 % of a part's area inside at the worst sampled frame). The burial cost against the
    clip's own poses (the two parts meet at the tail's root) keeps the stride clear of it."""
    from conftest import real_mix
    from skinmixer.pipeline import mix
    recipe = dict(real_mix("tail"), animations=["fox:Survey"])
    (on,) = mix(recipe).report["animations"]
    (off,) = mix(dict(recipe, completion={"burial": 0.0})).report["animations"]
    assert off["self_intersection"] > 0.1 and on["self_intersection"] < 0.02, (off, on)
