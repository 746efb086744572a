"""Issue 14's corpus (tests/real_mixes.py GAME_MIXES): free game characters - low-poly,
blended over whole regions, 4-skin humanoids, segmented robots - mixed with each other and
the older assets. Each closes, keeps everything beyond the seam band verbatim, leaves nothing
floating, shows no seam outline, and warns only as GAME_WARNINGS says."""

import numpy as np
import pytest

from conftest import assert_valid, mixed_still
from real_mixes import GAME_MIXES, GAME_WARNINGS
from seams import seam_colours
from skinmixer.gltf import write

NAMES = sorted(GAME_MIXES)
slow = pytest.mark.slow


@slow
@pytest.mark.parametrize("name", NAMES)
def test_game_mix_is_closed_and_in_one_body(name):
    r = mixed_still(name)
    m = r.report["mesh"]
    assert m["open_seam_edges"] == 0 and m["non_manifold_edges_added"] == 0 and m["new_border_edges"] == 0
    # The inputs' own open borders (the pieces' sleeves) stay open; none is added.
    assert m["boundary_loops_out"] <= m["boundary_loops_in"]
    assert m["bodies"] == 1 and m["main_body_models"] == sorted(r.plan.order), m["main_body_models"]
    assert m["preserved_faces_verbatim"] == m["preserved_faces"]


@slow
@pytest.mark.parametrize("name", NAMES)
def test_game_mix_warns_only_as_expected(name):
    codes = {w["code"] for w in mixed_still(name).report["warnings"]}
    assert codes <= GAME_WARNINGS[name], codes - GAME_WARNINGS[name]
    assert "floating_body" not in codes


@slow
@pytest.mark.parametrize("name", NAMES)
def test_game_mix_junction_is_a_band(name):
    m = mixed_still(name).report["mesh"]
    w = m["junction_width"]
    assert m["junction_band_edges"]["p95"] <= w + 1, m["junction_band_edges"]
    assert m["kept_far_faces"] > 0 and m["kept_far_verbatim"] == m["kept_far_faces"]


@slow
@pytest.mark.parametrize("name", NAMES)
def test_game_mix_seam_has_no_outline(name):
    model = mixed_still(name).model
    seam, around = seam_colours(model)
    assert len(seam)
    diff = np.abs(model.mesh.colors[0][seam, :3] - around).max(axis=1)
    assert diff.max() < 0.1, (diff.max(), int((diff >= 0.1).sum()), len(seam))


@slow
def test_a_part_resting_on_the_body_away_from_the_graft_keeps_its_faces():
    """The T-rex head on the cyberpunk (issue 14): placed against the coat's tall collar,
    the skull touched the body's kept side, and every face within 3 h of it went to the
    junction, the skull remeshed into a blob (33 of the head's 256 vertices kept). Only
    faces near a presence = 1/2 line stop short of the other part now; the skull away
    from the neck is the input's (118 kept, its eyes and teeth with them)."""
    r = mixed_still("trex_head")
    lost = next((w for w in r.report["warnings"] if w["code"] == "part_mostly_lost" and w["model"] == "rex"), None)
    kept = lost["kept"] if lost else None
    assert kept is None or kept >= 100, lost
    assert r.report["mesh"]["junction_faces"] < 180


@slow
def test_game_mixes_write_valid_glb(tmp_path):
    paths = []
    for name in ("mermaid", "beetle_tail", "game_arm_swap"):
        paths.append(tmp_path / f"{name}.glb")
        write(mixed_still(name).model, paths[-1])
    assert_valid(*paths)


@slow
def test_multi_skin_characters_mix_like_single_mesh_ones():
    """cyberpunk_Character is 4 meshes (body, sword, ...) with 4 skins over one skeleton: it
    is read as one skinned mesh, and every one of its meshes is in the output, verbatim."""
    r = mixed_still("game_arm_swap")
    cyber = r.plan.models["cyber"]
    assert cyber.mesh.n_faces == 7520 and cyber.skin.joints.shape[0] == cyber.mesh.n_vertices
    assert len(cyber.materials.materials) == 7
    mine = r.surface.face_model == r.surface.models.index("cyber")
    kept_materials = set(cyber.mesh.face_material[r.surface.face_source[mine]].tolist())
    assert kept_materials == set(range(7))


@slow
@pytest.mark.parametrize("name", ["deer_taur", "three_legs", "game_arm_swap", "mermaid"])
def test_game_mix_clips_keep_their_own_parts_exact(name):
    """Every clip of the mix (a contact-moved replace, a remove with the band's remapped
    weights, a 4-skin humanoid, a posed donor): the far field within 1e-5, and the completed
    part not held still for most of the clip."""
    from conftest import ASSETS
    from skinmixer.pipeline import mix
    models, actions = GAME_MIXES[name]
    mixed_still(name)                                   # skips without the assets
    r = mix({"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
             "name": name})
    clips = r.report["animations"]
    assert clips and max(a["far_field_error"] for a in clips) < 1e-5
    # Issue 16: the taur's hooves (IK targets) stay over the floor under the rider's crouches.
    assert max(a["foot_below_ground"] for a in clips) <= 0.005
    assert sum(a["frozen_fraction"] >= 0.5 for a in clips) <= max(1, len(clips) // 20)
