"""Surface fusion on real mixes: closed seams, verbatim preserved faces, junction quality (paper §6)."""

import numpy as np
import pytest

from conftest import ASSETS, REAL_MIXES, ROOT, asset
from skinmixer.plan import make_plan
from skinmixer.recipe import parse_recipe
from skinmixer.surface import fuse

SAMPLES = ROOT / "sample_assets"


def _mix(models, actions, base=ASSETS):
    if base == ASSETS:
        asset("fox")
    spec = {k: (v if isinstance(v, dict) else {"path": v}) for k, v in models.items()}
    plan = make_plan(parse_recipe({"models": spec, "actions": actions}, base, "test"))
    return plan, fuse(plan)


MIXES = {
    **{name: (models, actions, ASSETS) for name, (models, actions) in REAL_MIXES.items()},
    "remove": ({"man": "cesium_man.glb"}, [{"op": "remove", "target": "man:leg_joint_L_1"}], ASSETS),
    "sample_centaur": ({"horse": {"path": "quadruped.glb", "scale": 1.6}, "human": "humanoid.glb"},
                       [{"op": "replace", "target": "horse:neck_01", "source": "human:spine_01"}], SAMPLES),
    # An attach whose part only touches the receiver: the receiver is opened under it.
    "sample_tail": ({"human": "humanoid.glb", "dog": "quadruped.glb"},
                    [{"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"}], SAMPLES),
    # Thin fins whose roots blend away: their tips must not float beside the junction.
    "mermaid": ({"fish": {"path": "dolphin.glb", "pose": {"body": [-90, 0, 0]}}, "human": "humanoid.glb"},
                [{"op": "replace", "target": "fish:head", "source": "human:spine_01"}], SAMPLES),
    # Thin wings from the back: both must join the body.
    "winged": ({"human": "humanoid.glb",
                "bird": {"path": "bird.glb", "pose": {"wing_01.l": [0, 30, 35], "wing_01.r": [0, -30, -35]}}},
               [{"op": "attach", "target": "human:spine_03", "source": "bird:wing_01.l", "include_parent": True},
                {"op": "attach", "target": "human:spine_03", "source": "bird:wing_01.r", "include_parent": True}], SAMPLES),
    # More of the assets README's suggested mixes: a head swap, a leg swap, a robot leg.
    "anthro_fox": ({"human": "mannequiny.glb", "fox": {"path": "fox.glb", "scale": 0.01}},
                   [{"op": "replace", "target": "human:neck_01", "source": "fox:b_Neck_04"}], ASSETS),
    "leg_swap": ({"human": "mannequiny.glb", "man": "cesium_man.glb"},
                 [{"op": "replace", "target": "human:thigh.l", "source": "man:leg_joint_L_1"}], ASSETS),
    "robot_leg": ({"man": "cesium_man.glb", "robot": {"path": "robot_expressive.glb", "scale": "auto"}},
                  [{"op": "replace", "target": "man:leg_joint_R_1", "source": "robot:UpperLeg.R"}], ASSETS),
}
# The inputs whose preserved faces the junction joins into one connected main body. Where
# the piece at the seam is separate in the input (mannequiny's torso, robot_expressive's
# rigid arm) it is kept whole beside the junction rather than cut.
JOINED = {"tail": ["fox", "man"], "remove": ["man"], "sample_centaur": ["horse", "human"], "arm_swap": ["human", "man"],
          "composite": ["human", "man"], "centaur": ["fox"], "robot_arm": ["human"], "sample_tail": ["dog", "human"],
          "mermaid": ["fish", "human"], "winged": ["bird", "human"], "anthro_fox": ["fox"], "leg_swap": ["man"],
          "robot_leg": ["man"]}


@pytest.fixture(scope="module", params=sorted(MIXES))
def mixed(request):
    models, actions, base = MIXES[request.param]
    plan, surf = _mix(models, actions, base)
    return request.param, plan, surf


def test_seam_is_closed_and_manifold(mixed):
    name, plan, s = mixed
    st = s.stats
    assert st["open_seam_edges"] == 0
    assert st["non_manifold_edges_added"] == 0
    assert st["new_border_edges"] == 0                    # no new hole anywhere
    assert st["boundary_loops_out"] == st["boundary_loops_surviving"]   # only the input's open loops
    assert st["junction_faces"] > 0 and st["preserved_faces"] > 0
    # Orientation: no directed half-edge twice (the junction agrees with the preserved faces).
    from skinmixer.topology import weld_by_position
    T = weld_by_position(s.positions)[s.triangles]
    he = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    in_junction = np.tile(s.face_model < 0, 3)
    u, inv, cnt = np.unique(he, axis=0, return_inverse=True, return_counts=True)
    bad = (cnt[inv.ravel()] > 1) & in_junction
    assert bad.sum() <= max(2, 0.002 * in_junction.sum()), bad.sum()
    assert st["main_component_models"] == JOINED[name]
    # Nothing floats: every model's preserved part touches the body (within a voxel), as the
    # pieces of a segmented input touch each other.
    assert st["main_body_models"] == sorted(plan.order)


def test_preserved_faces_are_verbatim(mixed):
    _, plan, s = mixed
    for mi, name in enumerate(s.models):
        src = plan.models[name].mesh
        faces = np.nonzero(s.face_model == mi)[0]
        assert np.array_equal(s.positions[s.triangles[faces]], src.positions[src.triangles[s.face_source[faces]]])
        verts = np.nonzero(s.vertex_model == mi)[0]
        assert np.array_equal(s.positions[verts], src.positions[s.vertex_source[verts]])


def test_junction_quality(mixed):
    name, _, s = mixed
    st = s.stats
    r, a = st["junction_edge_ratio"], st["junction_min_angle_deg"]
    assert 0.7 <= r["median"] <= 1.4, r
    assert a["median"] > 30, a
    assert st["junction_quad_ratio"] > 0.7
    # Graded from the fox's 9 cm edges to the humanoid's 1 cm: few slivers anywhere.
    assert r["p5"] > 0.35, r
    # A fan cap is the fallback for a loop without a partner; no real mix needs one.
    assert st["fallback_caps"] == 0
    # Fold-overs (two faces bent by more than 120 degrees) are rare: the composite keeps a
    # 6-edge pleat, the winged humanoid one edge; a few may come and go with rounding.
    assert st["junction_folded_edges"] <= max(3, 0.01 * st["junction_faces"]), st["junction_folded_edges"]
    # The junction continues the preserved surface: the median bend across the seam stays
    # well under the inputs' own facet angles (50-80 degrees at their p95 on these mixes).
    assert st["seam_dihedral_deg"]["median"] < 45, st["seam_dihedral_deg"]


def test_donated_parts_keep_their_size(mixed):
    """Each model's preserved part keeps its rest-pose size (robot_expressive's bind space is
    1/70 of it: mixed there, its arm came out a few millimetres long)."""
    name, plan, s = mixed
    height = np.ptp(s.positions[:, 1])
    for mi, model in enumerate(s.models):
        part = s.positions[s.vertex_model == mi]
        if len(part):
            assert np.ptp(part, axis=0).max() > 0.1 * height, (model, np.ptp(part, axis=0), height)


def test_birth_records_cover_junction(mixed):
    _, plan, s = mixed
    junction = s.vertex_model < 0
    assert junction.any()
    j = s.junction
    assert ((j.face >= 0).any(axis=0) | ~junction).all()           # every junction vertex has a source point
    assert np.allclose(j.bary.sum(axis=2)[j.face >= 0], 1.0)


def test_fusion_is_deterministic():
    models, actions, base = MIXES["tail"]
    _, a = _mix(models, actions, base)
    _, b = _mix(models, actions, base)
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.triangles, b.triangles)


def test_a_mesh_coarser_than_its_part_still_gives_a_closed_surface():
    """rigged_simple's 2.2-unit edges circle a radius-1 cylinder: the paper's voxel (0.8 x
    the mean edge) could not resolve it, and no face has presence 1 away from the blend."""
    _, s = _mix({"s": "rigged_simple.glb"}, [{"op": "detach", "target": "s:Bone.001"}])
    st = s.stats
    assert st["junction_faces"] > 0 and st["open_seam_edges"] == 0 and st["boundary_loops_out"] == 0
    assert st["voxel"] < 0.8 * 2.2 / 2


HARD = {
    # A human torso on the quadruped robot, a rigid robot arm hanging along a torso, a 2-bone
    # cylinder coarser than itself: fan caps may be needed (and reported), but the seam is
    # closed, manifold and adds no hole.
    "robot_centaur": ({"bot": "quadruped_robot.glb", "man": "cesium_man.glb"},
                      [{"op": "replace", "target": "bot:eyes", "source": "man:Skeleton_torso_joint_2"}]),
    "robot_arm_on_cesium": ({"man": "cesium_man.glb", "robot": {"path": "robot_expressive.glb", "scale": "auto"}},
                            [{"op": "replace", "target": "man:Skeleton_arm_joint_L__4_", "source": "robot:UpperArm.L"}]),
}


@pytest.mark.parametrize("name", sorted(HARD))
def test_hard_mixes_still_close(name):
    models, actions = HARD[name]
    _, s = _mix(models, actions)
    st = s.stats
    assert st["open_seam_edges"] == 0 and st["non_manifold_edges_added"] == 0 and st["new_border_edges"] == 0
    assert st["boundary_loops_out"] == st["boundary_loops_surviving"]
    assert st["fallback_caps"] <= 3
