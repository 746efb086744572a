"""Surface fusion on real and sample mixes: closed seams, verbatim preserved faces, junction
quality (paper section 6). The figures are measured on the fused mesh by skinmixer.metrics
and checked against what the stage says it did."""

import numpy as np
import pytest

from conftest import ASSETS, REAL_MIXES, asset, mixed, mixed_sample, mixed_still, sample_marks
from real_mixes import SURFACE_MIXES
from skinmixer.fusion import fuse
from skinmixer.geometry.edges import weld_by_position
from skinmixer.metrics import mesh_metrics
from skinmixer.pipeline import plan_recipe

SAMPLES = ["centaur", "humanoid_tail", "mermaid", "winged_humanoid"]
# The inputs whose preserved faces the junction joins into one connected main body. Where
# the piece at the seam is separate in the input (mannequiny's torso, robot_expressive's
# rigid arm) it is kept whole beside the junction rather than cut.
JOINED = {"tail": ["fox", "man"], "remove": ["man"], "centaur": ["fox"], "arm_swap": ["human", "man"],
          "composite": ["human", "man"], "robot_arm": ["human"], "sample:centaur": ["horse", "human"],
          "sample:humanoid_tail": ["dog", "human"], "sample:mermaid": ["fish", "human"],
          "sample:winged_humanoid": ["bird", "human"], "anthro_fox": ["fox"], "leg_swap": ["man"],
          "robot_leg": ["man"]}


def fused(models, actions):
    """(plan, surface) of a surface-only mix of real assets."""
    asset("fox")
    spec = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
    plan = plan_recipe({"models": spec, "actions": actions, "name": "test"})
    return plan, fuse(plan)


def measured(plan, s):
    """Contract 3's mesh figures of a fused surface, measured on it."""
    return mesh_metrics(s.positions, s.triangles, s.junction_faces, [plan.models[n].mesh for n in s.models],
                        s.models, s.facts["voxel"], plan.recipe.fusion)


# The real-asset mixes are slow (seconds each); most sample mixes are in the quick loop.
CASES = ([pytest.param(n, marks=pytest.mark.slow) for n in sorted(REAL_MIXES) + sorted(SURFACE_MIXES)]
         + [pytest.param(f"sample:{n}", marks=sample_marks(n)) for n in SAMPLES])


@pytest.fixture(scope="module", params=CASES)
def case(request):
    name = request.param
    if name.startswith("sample:"):
        r = mixed_sample(name[7:])
        plan, s = r.plan, r.surface
    elif name in REAL_MIXES:
        r = mixed(name)
        plan, s = r.plan, r.surface
    else:
        plan, s = fused(*SURFACE_MIXES[name])
    return name, plan, s, measured(plan, s)


def test_seam_is_closed_and_manifold(case):
    name, plan, s, m = case
    assert m["open_seam_edges"] == 0
    assert m["non_manifold_edges_added"] == 0
    assert m["new_border_edges"] == 0                    # no new hole anywhere
    assert m["boundary_loops_out"] == m["boundary_loops_surviving"]   # only the input's open loops
    assert m["junction_faces"] > 0 and m["preserved_faces"] > 0
    # Orientation: no directed half-edge twice (the junction agrees with the preserved faces).
    T = weld_by_position(s.positions)[s.triangles]
    he = np.concatenate([T[:, [0, 1]], T[:, [1, 2]], T[:, [2, 0]]])
    in_junction = np.tile(s.junction_faces, 3)
    u, inv, cnt = np.unique(he, axis=0, return_inverse=True, return_counts=True)
    bad = (cnt[inv.ravel()] > 1) & in_junction
    assert bad.sum() <= max(2, 0.002 * in_junction.sum()), bad.sum()
    assert m["main_component_models"] == JOINED[name]
    # Nothing floats: every model's preserved part touches the body (within a voxel), as the
    # pieces of a segmented input touch each other.
    assert m["main_body_models"] == sorted(plan.order)


def test_preserved_faces_are_verbatim_and_the_metrics_see_it(case):
    _, plan, s, m = case
    for mi, name in enumerate(s.models):
        src = plan.models[name].mesh
        faces = np.nonzero(s.face_model == mi)[0]
        assert np.array_equal(s.positions[s.triangles[faces]], src.positions[src.triangles[s.face_source[faces]]])
        verts = np.nonzero(s.vertex_model == mi)[0]
        assert np.array_equal(s.positions[verts], src.positions[s.vertex_source[verts]])
    # The metrics find them on their own, by matching corners against the inputs.
    assert m["preserved_faces_verbatim"] == m["preserved_faces"] == int((s.face_model >= 0).sum())
    assert m["junction_faces"] == int(s.junction_faces.sum())


def test_junction_quality(case):
    name, _, s, m = case
    r, a = m["junction_edge_ratio"], m["junction_min_angle_deg"]
    assert 0.7 <= r["median"] <= 1.4, r
    assert a["median"] > 30, a
    # The quads the metrics count (consecutive pairs) are at least those the stage made.
    assert m["junction_quad_ratio"] >= 2 * s.facts["quad_pairs"] / m["junction_faces"] - 1e-12 > 0.7
    # Graded from the fox's 9 cm edges to the humanoid's 1 cm: few slivers anywhere.
    assert r["p5"] > 0.35, r
    # A fan cap is the fallback for a loop without a partner; no real mix needs one.
    assert s.facts["fallback_caps"] == 0
    # Fold-overs (two faces bent by more than 120 degrees) are rare: the composite keeps a
    # 6-edge pleat, the winged humanoid one edge; a few may come and go with rounding.
    assert m["junction_folded_edges"] <= max(3, 0.01 * m["junction_faces"]), m["junction_folded_edges"]
    # The junction continues the preserved surface: the median bend across the seam stays
    # well under the inputs' own facet angles (50-80 degrees at their p95 on these mixes).
    assert m["seam_dihedral_deg"]["median"] < 45, m["seam_dihedral_deg"]


def test_every_cut_loop_is_stitched(case):
    """The stage's own count: every cut loop paired or opened, none capped."""
    _, _, s, _ = case
    f = s.facts
    assert f["loops_paired"] == f["loops_cut"] > 0 or f["holes_opened"] > 0
    assert f["fallback_caps"] == 0 and f["fallback_flipped"] == 0


def test_donated_parts_keep_their_size(case):
    """Each model's preserved part keeps its rest-pose size (robot_expressive's bind space is
    1/70 of it: mixed there, its arm came out a few millimetres long)."""
    name, plan, s, _ = case
    height = np.ptp(s.positions[:, 1])
    for mi, model in enumerate(s.models):
        part = s.positions[s.vertex_model == mi]
        if len(part):
            assert np.ptp(part, axis=0).max() > 0.1 * height, (model, np.ptp(part, axis=0), height)


def test_birth_records_cover_junction(case):
    _, plan, s, _ = case
    junction = s.vertex_model < 0
    assert junction.any()
    j = s.junction
    assert ((j.face >= 0).any(axis=0) | ~junction).all()           # every junction vertex has a source point
    assert np.allclose(j.bary.sum(axis=2)[j.face >= 0], 1.0)


@pytest.mark.slow
def test_fusion_is_deterministic():
    a = fused(*REAL_MIXES["tail"])[1]
    b = mixed("tail").surface
    assert np.array_equal(a.positions, b.positions) and np.array_equal(a.triangles, b.triangles)


@pytest.mark.slow
def test_fusion_params_reach_the_stage():
    """A recipe's "fusion" object is the stage's: a coarser voxel; the paper's whole fuzzy
    region (``junction_width`` 0) instead of the seam band on an arm blended far down."""
    models, actions = REAL_MIXES["tail"]
    spec = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
    asset("fox")
    coarse = fuse(plan_recipe({"models": spec, "actions": actions, "fusion": {"voxel_factor": 1.6}}))
    assert coarse.facts["voxel"] > 1.5 * mixed("tail").surface.facts["voxel"]
    models, actions = REAL_MIXES["arm_swap"]
    spec = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
    paper = fuse(plan_recipe({"models": spec, "actions": actions, "fusion": {"junction_width": 0}}))
    assert paper.junction_faces.sum() > 2 * mixed("arm_swap").surface.junction_faces.sum()


def test_a_mesh_coarser_than_its_part_still_gives_a_closed_surface():
    """rigged_simple's 2.2-unit edges circle a radius-1 cylinder: the paper's voxel (0.8 x
    the mean edge) could not resolve it, and no face has presence 1 away from the blend."""
    r = mixed_still("coarse_cylinder")
    plan, s = r.plan, r.surface
    m = measured(plan, s)
    assert m["junction_faces"] > 0 and m["open_seam_edges"] == 0 and m["boundary_loops_out"] == 0
    assert s.facts["voxel"] < 0.8 * 2.2 / 2


@pytest.mark.slow
@pytest.mark.parametrize("name", ["robot_centaur", "robot_arm_on_cesium"])
def test_hard_mixes_still_close(name):
    """Fan caps may be needed (and reported), but the seam is closed, manifold and adds no hole."""
    r = mixed_still(name)
    plan, s = r.plan, r.surface
    m = measured(plan, s)
    assert m["open_seam_edges"] == 0 and m["non_manifold_edges_added"] == 0 and m["new_border_edges"] == 0
    assert m["boundary_loops_out"] == m["boundary_loops_surviving"]
    assert s.facts["fallback_caps"] <= 3
