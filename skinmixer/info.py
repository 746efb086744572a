"""Facts about a model for ``skinmixer info``: joint tree, clips, mesh statistics."""

from __future__ import annotations

import numpy as np

from .model import Model
from .skinning import rest_bounds
from .geometry.components import face_components
from .geometry.edges import weld_by_position
from .geometry.loops import count_border_loops

AXES = ("X", "Y", "Z")


def up_axis_guess(positions: np.ndarray) -> str:
    """Signed axis the character most likely stands along, e.g. ``"+Y"``.

    Characters are mirror-symmetric left to right and stand on the ground: the up axis
    is the non-lateral axis whose lower bound is nearest the ground plane, else the
    longest non-lateral axis.

    Parameters
    ----------
    positions : (V, 3) rest-pose positions
    """
    lo, hi = positions.min(axis=0), positions.max(axis=0)
    size = np.maximum(hi - lo, 1e-12)
    diag = float(np.linalg.norm(size))
    centre = (lo + hi) / 2
    # Lateral axis: the one about which the point set is most symmetric and centred on 0.
    asym = [abs(np.median(positions[:, a])) / size[a] + abs(centre[a]) / size[a] for a in range(3)]
    lateral = int(np.argmin(asym))
    others = [a for a in range(3) if a != lateral]
    grounded = [a for a in others if abs(lo[a]) < 0.02 * diag and hi[a] > 0]
    if len(grounded) == 1:
        return "+" + AXES[grounded[0]]
    up = max(others, key=lambda a: size[a])
    return ("+" if abs(hi[up]) >= abs(lo[up]) else "-") + AXES[up]


def model_info(model: Model) -> dict:
    """JSON-ready description of ``model``.

    Returns
    -------
    dict with ``joints`` (name, parent, depth, vertices weighted), ``clips`` (name,
    start, duration, keyframes, channels), ``mesh`` (vertices, triangles, components,
    open boundary loops, materials, UV / colour sets, morph targets), ``bbox`` (min,
    max, size of the rest pose), ``up_axis_guess`` and the ``height`` along it, in ``units``
    (glTF's metres: a character 85 units tall is 85 m tall in an engine).
    """
    sk, mesh, skin = model.skeleton, model.mesh, model.skin
    weighted = np.bincount(skin.joints[skin.weights > 0], minlength=sk.n_joints)
    depth = sk.depths()
    joints = [{"name": sk.names[j], "parent": sk.names[sk.parents[j]] if sk.parents[j] >= 0 else None,
               "depth": int(depth[j]), "vertices": int(weighted[j])} for j in range(sk.n_joints)]
    clips = []
    for c in model.clips:
        keys = max([t.times.size for t in c.tracks] + [t.times.size for t in c.morph_tracks] + [0])
        channels = {p: sum(1 for t in c.tracks if t.path == p) for p in ("translation", "rotation", "scale")}
        channels["weights"] = len(c.morph_tracks)
        interps = sorted({t.interpolation for t in c.tracks} | {t.interpolation for t in c.morph_tracks})
        clips.append({"name": c.name, "start": c.start, "duration": round(c.duration, 6), "keyframes": keys,
                      "channels": channels, "interpolation": interps})
    canon = weld_by_position(mesh.positions)
    tris = canon[mesh.triangles]
    comps = face_components(tris, mesh.n_vertices)
    lo, hi, rest = rest_bounds(model)
    up = up_axis_guess(rest)
    return {
        "name": model.name,
        "joints": joints,
        "roots": [sk.names[j] for j in range(sk.n_joints) if sk.parents[j] < 0],
        "clips": clips,
        "mesh": {
            "vertices": mesh.n_vertices,
            "triangles": mesh.n_faces,
            "components": int(comps.max() + 1) if comps.size else 0,
            "open_boundary_loops": count_border_loops(tris),
            "materials": len(model.materials.materials),
            "uv_sets": len(mesh.uvs),
            "color_sets": len(mesh.colors),
            "morph_targets": [t.name for t in mesh.morph_targets],
            "max_influences": skin.max_influences,
            "images": len(model.materials.images),
        },
        "bbox": {"min": lo.tolist(), "max": hi.tolist(), "size": (hi - lo).tolist(),
                 "diagonal": float(np.linalg.norm(hi - lo))},
        "up_axis_guess": up,
        "height": float((hi - lo)[AXES.index(up[1])]),
        "units": "m",
    }


def format_info(info: dict) -> str:
    """Human-readable text of :func:`model_info`'s result."""
    lines = [f"{info['name']}: {len(info['joints'])} joints, {len(info['clips'])} clips, "
             f"{info['mesh']['vertices']} vertices, {info['mesh']['triangles']} triangles"]
    lines.append("joints (name, vertices weighted):")
    for j in _tree_order(info["joints"]):
        lines.append(f"  {'  ' * j['depth']}{j['name']}  ({j['vertices']})")
    lines.append("clips:")
    for c in info["clips"]:
        ch = c["channels"]
        lines.append(f"  {c['name']}: {c['duration']:.3f} s, {c['keyframes']} keys, "
                     f"T/R/S/W channels {ch['translation']}/{ch['rotation']}/{ch['scale']}/{ch['weights']}, "
                     f"{'/'.join(c['interpolation'])}")
    if not info["clips"]:
        lines.append("  (none)")
    m = info["mesh"]
    lines.append(f"mesh: {m['vertices']} vertices, {m['triangles']} triangles, {m['components']} components, "
                 f"{m['open_boundary_loops']} open boundary loops, {m['materials']} materials, "
                 f"{m['uv_sets']} UV sets, {m['color_sets']} colour sets, {len(m['morph_targets'])} morph targets, "
                 f"up to {m['max_influences']} influences")
    b = info["bbox"]
    fmt = lambda v: "(" + ", ".join(f"{x:.4g}" for x in v) + ")"
    lines.append(f"bbox: min {fmt(b['min'])} max {fmt(b['max'])} size {fmt(b['size'])}")
    lines.append(f"up axis (guess): {info['up_axis_guess']}; height {info['height']:.4g} {info['units']} "
                 "(glTF lengths are metres)")
    return "\n".join(lines)


def _tree_order(joints: list[dict]) -> list[dict]:
    """The joints depth first, children in file order under their parent (storage order
    can list a child of one leg after the other leg)."""
    kids: dict[str | None, list[dict]] = {}
    for j in joints:
        kids.setdefault(j["parent"], []).append(j)
    out, stack = [], list(reversed(kids.get(None, [])))
    while stack:
        j = stack.pop()
        out.append(j)
        stack.extend(reversed(kids.get(j["name"], [])))
    return out
