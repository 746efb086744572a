"""Every quality figure of the report (contract 3), measured on the output model itself:
:mod:`.mesh` (seam, topology, junction quality), :mod:`.band` (how narrow the junction is),
:mod:`.weights`, :mod:`.animation`."""

from .animation import far_field_error, jitter_ratio
from .band import seam_band
from .mesh import face_provenance, junction_faces, mesh_metrics, model_mesh_metrics
from .weights import weight_metrics

__all__ = ["face_provenance", "far_field_error", "jitter_ratio", "junction_faces", "mesh_metrics",
           "model_mesh_metrics", "seam_band", "weight_metrics"]
