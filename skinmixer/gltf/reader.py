"""Read a glb / glTF file into a :class:`~skinmixer.model.Model`.

What real character files do, and how it is handled:

* several meshes, primitives and skins are merged into one mesh with per-face material
  ids; primitives that share their vertex accessors share their vertices;
* skins that disagree on a joint's inverse bind matrix by a rigid offset are reconciled
  by moving that skin's vertices (the offset must be the same for all its joints);
* meshes without a skin under a joint node (robot arms) become weight 1 on that joint;
* non-joint ancestors of the skeleton (COLLADA's Z_UP node, Blender's Armature node) are
  folded into the root joints when they are static similarities, else become joints;
* the skinned node's own transform is ignored, as the specification requires;
* ``JOINTS_n`` / ``WEIGHTS_n`` sets of any count, normalized integer weights, weight sums
  off 1 (renormalized, one warning), non-indexed geometry (welded where every attribute
  agrees), strips and fans, sparse accessors, LINEAR / STEP / CUBICSPLINE samplers,
  morph targets and their weight tracks.

This module assembles the model; the work is split by topic: :mod:`.skins` (which nodes
are joints, the skeleton), :mod:`.meshes` and :mod:`.primitives` (geometry and
influences), :mod:`.materials`, :mod:`.animations`.
"""

from __future__ import annotations

import logging
from pathlib import Path

import numpy as np

from ..errors import GltfError
from ..model import Model
from ..transforms import invert_affine
from .animations import read_clips
from .document import Document, load_document
from .materials import read_materials
from .meshes import read_geometry
from .scene import read_nodes
from .skins import read_rig

log = logging.getLogger("skinmixer.gltf")


class _Warnings:
    """Logs each kind of warning once per file."""

    def __init__(self, path: str):
        self.path, self.seen = path, set()

    def __call__(self, key: str, message: str):
        if key not in self.seen:
            self.seen.add(key)
            log.warning("%s: %s", self.path, message)


def read(path) -> Model:
    """Load a rigged model from a .glb or .gltf file.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Model

    Raises
    ------
    GltfError
        The file is malformed, unsupported, or has no skeleton. The message names the
        file and the JSON location.
    """
    doc = load_document(path)
    try:
        with np.errstate(all="ignore"):   # overflow is detected and reported, not warned about
            return _model(doc)
    except (GltfError, RecursionError, MemoryError) as e:
        if isinstance(e, GltfError):
            raise
        raise GltfError(doc.path, "", f"file is too large or too deeply nested ({e.__class__.__name__})") from None


def _model(doc: Document) -> Model:
    """The Model of a loaded document: skeleton, then geometry, materials and clips."""
    warn = _Warnings(doc.path)
    g = read_nodes(doc)
    nodes = doc.array("nodes")
    mesh_nodes = [i for i in g.in_scene if "mesh" in nodes[i]]
    rig = read_rig(doc, g, mesh_nodes, warn)
    geometry = read_geometry(doc, g, rig, mesh_nodes, warn)
    materials = read_materials(doc, geometry.mat_map, warn)
    clips = read_clips(doc, rig.jindex, rig.fold_trs, geometry.morph_offsets, warn)
    model = Model(Path(doc.path).stem, geometry.mesh, rig.skeleton, geometry.skin, clips, materials)
    _check_finite(doc, model)
    _check_extent(doc, model)
    return model


OUTLIER = 1e4       # a value this many times the model's own extent is corrupt, not art


def _check_extent(doc: Document, model: Model):
    """Finite but absurd: one vertex, joint or keyed translation ten thousand times farther
    from the mesh's centre than the bulk of its vertices (a flipped exponent bit gives
    1e38 from a 0.77), or a joint scale beyond 1e4. Every threshold is relative to the
    model: the distance within which 90 % of the vertices lie."""
    mesh, sk = model.mesh, model.skeleton
    if not len(mesh.positions):
        return
    centre = np.median(mesh.positions, axis=0)
    d = np.abs(mesh.positions - centre).max(axis=1)
    size = float(np.percentile(d, 90))
    if size <= 0:
        return
    limit = OUTLIER * size

    def check(what: str, points: np.ndarray, label, offsets: bool = False):
        # Positions against the centre; local offsets (translation keys) by their length.
        far = np.abs(points.reshape(-1, 3) - (0.0 if offsets else centre)).max(axis=1)
        if offsets:
            far = far - np.abs(centre).max()
        if far.size and far.max() > limit:
            i = int(np.argmax(far))
            where = "moves" if offsets else "lies"
            raise GltfError(doc.path, "", f"{what} {label(i)} {where} {far[i]:.3g} from the mesh's centre, "
                                          f"{far[i] / size:.3g} times the distance within which 90 % of the "
                                          f"vertices lie (limit {OUTLIER:.0e}): a corrupted value?")
    check("mesh vertex", mesh.positions, str)
    check("joint", sk.bind_matrices[:, :3, 3], lambda i: repr(sk.names[i]))
    check("joint", sk.translations, lambda i: f"{sk.names[i]!r} (its rest translation)", offsets=True)
    for c in model.clips:
        for t in c.tracks:
            if t.path == "translation":
                check(f"animation {c.name!r}: joint", t.values, lambda i, j=t.joint: f"{sk.names[j]!r} (key {i})",
                      offsets=True)
    scales = [("joint", sk.scales, lambda i: repr(sk.names[i]))]
    scales += [(f"animation {c.name!r}: joint", t.values, lambda i, j=t.joint: f"{sk.names[j]!r} (key {i})")
               for c in model.clips for t in c.tracks if t.path == "scale"]
    for what, v, label in scales:
        big = np.abs(v.reshape(-1, 3)).max(axis=1)
        if big.size and big.max() > OUTLIER:
            raise GltfError(doc.path, "", f"{what} {label(int(np.argmax(big)))} has scale {big.max():.3g}, "
                                          f"beyond the limit of {OUTLIER:.0e}: a corrupted value?")


def _check_finite(doc: Document, model: Model):
    """Finite inputs can still overflow once combined (huge scales times huge offsets)."""
    mesh, sk = model.mesh, model.skeleton
    arrays = [("mesh positions", mesh.positions), ("joint transforms", sk.translations),
              ("joint transforms", sk.scales), ("bind matrices", sk.bind_matrices)]
    arrays += [("normals", mesh.normals)] if mesh.normals is not None else []
    arrays += [("morph targets", t.positions) for t in mesh.morph_targets]
    arrays += [(f"animation {c.name!r}", t.values) for c in model.clips for t in c.tracks]
    for what, a in arrays:
        if not np.isfinite(a).all():
            raise GltfError(doc.path, "", f"{what} overflow when combined with the node transforms")
    if not np.isfinite(invert_affine(sk.bind_matrices)).all():
        raise GltfError(doc.path, "", "bind matrices overflow when inverted")
