"""Rigid, segmented characters: a remove where no face is fuzzy and nothing is fused drops the
pieces whole and closes nothing it did not open (issue 14: it used to crash)."""

import pytest

from conftest import ASSETS, asset
from real_mixes import RIGID_REMOVES
from skinmixer.cli import main
from skinmixer.pipeline import mix

pytestmark = pytest.mark.slow


@pytest.mark.parametrize("name", sorted(RIGID_REMOVES))
def test_a_rigid_remove_keeps_whole_pieces_and_opens_nothing(name):
    models, actions = RIGID_REMOVES[name]
    asset(models["bot"]["path"][:-4])
    r = mix({"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
             "animations": "none", "name": name})
    m, s = r.report["mesh"], r.surface
    assert m["open_seam_edges"] == 0 and m["new_border_edges"] == 0 and m["non_manifold_edges_added"] == 0
    assert m["boundary_loops_out"] == m["boundary_loops_surviving"] <= m["boundary_loops_in"]
    assert m["preserved_faces_verbatim"] == m["preserved_faces"] > 0
    # The removed joints' pieces are gone: no kept face is weighted to the removed subtree.
    gone = ~r.plan.geometry["bot"]
    src = r.plan.models["bot"]
    faces = s.face_source[s.face_model == 0]
    w = src.skin.weights[src.mesh.triangles[faces]]
    assert not (gone[src.skin.joints[src.mesh.triangles[faces]]] & (w > 0.5)).any()
    assert m["faces"] < src.mesh.n_faces


def test_the_issue_command_exits_0(tmp_path):
    asset("beetle_bot")
    out = tmp_path / "x.glb"
    assert main(["--quiet", "mix", str(ASSETS / "beetle_bot.glb"), "--remove", "beetle_bot:rear_thumb_2.L",
                 "-o", str(out)]) == 0
    assert out.stat().st_size > 0
