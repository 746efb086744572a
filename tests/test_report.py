"""The report (contract 3): the stage's facts beside the figures measured on the output."""

import json

import numpy as np
import pytest

from conftest import ROOT, mixed_sample
from skinmixer import mix
from skinmixer.report import FUSION_FACTS


def test_report_holds_the_contract_keys_and_the_stage_facts():
    r = mixed_sample("centaur")
    rep = json.loads(json.dumps(r.report))                 # plain JSON
    assert {"skinmixer_version", "inputs", "timings_s", "skeleton", "mesh", "weights", "animations"} <= set(rep)
    m = rep["mesh"]
    for key in ("vertices", "faces", "preserved_faces", "junction_faces", "open_seam_edges", "non_manifold_edges_added",
                "boundary_loops_in", "boundary_loops_out", "junction_edge_ratio", "junction_min_angle_deg",
                "junction_quad_ratio"):
        assert key in m, key
    assert set(FUSION_FACTS) <= set(m)
    assert m["quad_pairs"] == r.surface.facts["quad_pairs"] and m["voxel"] == r.surface.facts["voxel"]
    assert {"max_influences", "max_sum_error", "preserved_weight_l1"} <= set(rep["weights"])
    assert {"total", "surface", "report"} <= set(rep["timings_s"])
    for a in rep["animations"]:
        assert {"name", "source", "frames", "far_field_error", "jitter_ratio"} <= set(a)


def test_preview_report_says_so_and_measures_nothing_it_did_not_do():
    r = mix(ROOT / "sample_assets" / "centaur.mix.json", preview=True)
    m = r.report["mesh"]
    assert m["preview"] is True and m["junction_faces"] == 0 and m["open_seam_edges"] is None
    assert m["faces"] == r.model.mesh.n_faces and r.report["animations"] == []


def test_bone_map_confidence_summarizes_the_guessed_joints():
    r = mixed_sample("centaur")
    conf = r.report["skeleton"]["bone_map_confidence"]
    assert set(conf) == set(r.plan.models)
    for m, c in conf.items():
        tg, cf = r.plan.bone_maps[m]
        guessed = np.asarray(cf)[~r.plan.kept[m]]
        assert c["guessed"] == len(guessed) and 0 <= c["min"] <= c["mean"] <= 1
        assert c["mean"] == pytest.approx(guessed.mean() if len(guessed) else 1.0, abs=1e-4)


def test_the_sections_side_by_side_give_the_sections_one_after_the_other():
    """The report's two sections, measured on two threads (the inputs' own figures found on
    a third meanwhile, as in a mix), are the sections measured alone."""
    from skinmixer import report
    from skinmixer.transfer import transfer
    r = mixed_sample("centaur")
    out = report.build_report(r.plan, r.surface, transfer(r.plan, r.surface), r.model, {})
    prov = report.output_provenance(r.plan, r.surface, r.model)
    alone = {"mesh": report.mesh_section(r.plan, r.surface, r.model, prov),
             "animations": report.animation_section(r.plan, r.surface, r.model, prov, {})}
    want = json.dumps(alone, sort_keys=True, default=float)
    assert json.dumps({k: out[k] for k in alone}, sort_keys=True, default=float) == want
    assert json.dumps({k: r.report[k] for k in alone}, sort_keys=True, default=float) == want
