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
    """The mech's torso on a wolf (wolf_taur) in the wolf's Walk, Idle_2_HeadLow and Death:
    completed from the mech's clips, it had its arms and belly in the wolf's back (4-5 % of
    its area); with the frame cost the completion picks poses that stay out (under 2 %). (The
    wolf's Idle was one of these until the bone maps read names: 1.7 % without the cost.)"""
    from conftest import ASSETS, asset
    from real_mixes import GAME_MIXES
    from skinmixer.pipeline import mix
    models, actions = GAME_MIXES["wolf_taur"]
    asset("quaternius/Wolf")
    recipe = {"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
              "animations": ["wolf:AnimalArmature|Walk", "wolf:AnimalArmature|Idle_2_HeadLow",
                             "wolf:AnimalArmature|Death"], "name": "t"}
    # The frame cost alone: the limb clearance, which turns what is left, is off on both sides.
    on = {a["name"]: a for a in mix(dict(recipe, completion={"limb_clearance": 0.0})).report["animations"]}
    off = {a["name"]: a for a in mix(dict(recipe, completion={"burial": 0.0, "limb_clearance": 0.0})).report["animations"]}
    for name in on:
        assert off[name]["self_intersection"] > 0.03 and on[name]["self_intersection"] < 0.02, (off[name], on[name])
