"""Metrics recomputed from the written output agree with the stages' own figures."""

from conftest import ROOT
from skinmixer import mix, save
from skinmixer.gltf import read
from skinmixer.report import mesh_metrics, weight_metrics


def test_metrics_from_the_written_glb(tmp_path):
    r = mix(ROOT / "sample_assets" / "centaur.mix.json")
    save(r.model, tmp_path / "c.glb")
    back = read(tmp_path / "c.glb")
    m = mesh_metrics(back)
    assert m["open_seam_edges"] == 0
    assert m["junction_faces"] == r.report["mesh"]["junction_faces"] > 0
    assert m["faces"] == r.report["mesh"]["faces"]
    assert abs(m["junction_quad_ratio"] - r.report["mesh"]["junction_quad_ratio"]) < 1e-9
    w = weight_metrics(back)
    assert w["max_influences"] <= 4 and w["max_sum_error"] < 1e-6
