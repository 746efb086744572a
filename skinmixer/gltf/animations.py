"""Animations of a glTF document as :class:`~skinmixer.model.Clip` objects.

Channels on joints become tracks (re-expressed under a folded root similarity), weight
channels on a mesh node become morph tracks; channels on other nodes, unsupported paths
and repeated node properties are ignored with a warning, and a clip animating nothing is
dropped. Samplers are checked: interpolation, non-negative strictly increasing times,
the output's value count, no zero rotation quaternion (rotations are normalized).
"""

from __future__ import annotations

import numpy as np

from ..limits import limit, over
from ..model import Clip, MorphTrack, Track
from ..transforms import quat_mul
from .accessors import FLOAT, NORMALIZABLE_INTS, read_accessor
from .document import Document



def animated_nodes(doc: Document) -> set[int]:
    """Nodes whose translation, rotation or scale some channel animates."""
    out = set()
    for a, anim in enumerate(doc.array("animations")):
        channels = anim.get("channels", [])
        if not isinstance(channels, list):
            raise doc.error(f"animations[{a}].channels", "must be an array")
        for c, ch in enumerate(channels):
            target = ch.get("target") if isinstance(ch, dict) else None
            if not isinstance(target, dict):
                raise doc.error(f"animations[{a}].channels[{c}].target", "must be an object")
            if target.get("path") in ("translation", "rotation", "scale") and "node" in target:
                doc.get("nodes", target["node"], f"animations[{a}].channels[{c}].target.node")
                out.add(target["node"])
    return out


def read_clips(doc: Document, jindex: dict[int, int], fold_trs: dict[int, tuple],
               morph_offsets: dict[int, tuple[int, int]], warn) -> list[Clip]:
    """Every animation that drives the skeleton or the morph targets, uniquely named.

    Parameters
    ----------
    doc : Document
    jindex : {node index: joint index}
    fold_trs : {joint index: (matrix, rotation, scale)} of the similarities folded into roots
    morph_offsets : {mesh node: (first output morph target, count)}
    warn : callable(key, message), logs once per key
    """
    clips, names = [], set()
    if len(doc.array("animations")) > limit("clips"):
        raise doc.error("animations", f"{len(doc.array('animations'))} clips exceed {over('clips')}")
    for a, anim in enumerate(doc.array("animations")):
        where = f"animations[{a}]"
        samplers = anim.get("samplers", [])
        if not isinstance(samplers, list):
            raise doc.error(f"{where}.samplers", "must be an array")
        cache: dict[tuple, tuple] = {}
        tracks, morph, seen = [], [], set()
        for c, ch in enumerate(anim.get("channels", [])):
            cw = f"{where}.channels[{c}]"
            if not isinstance(ch, dict):
                raise doc.error(cw, "must be an object")
            s = ch.get("sampler")
            if not isinstance(s, int) or isinstance(s, bool) or not 0 <= s < len(samplers):
                raise doc.error(f"{cw}.sampler", f"index {s!r} is not in {where}.samplers (which has {len(samplers)})")
            target = ch["target"]
            path = target.get("path")
            if path not in ("translation", "rotation", "scale", "weights"):
                if isinstance(path, str):
                    warn(f"path{path}", f"{cw}.target.path {path!r} is not supported; ignored")
                    continue
                raise doc.error(f"{cw}.target.path", "must be a string")
            if "node" not in target:
                continue
            node = target["node"]
            doc.get("nodes", node, f"{cw}.target.node")
            if (node, path) in seen:
                warn("dupchannel", f"{cw} animates a node property already animated; ignored")
                continue
            seen.add((node, path))
            if path == "weights":
                if node not in morph_offsets:
                    continue
                base, nt = morph_offsets[node]
                times, values, interp = _sampler(doc, samplers[s], f"{where}.samplers[{s}]", cache, s, nt)
                morph.append(MorphTrack(np.arange(base, base + nt), times, values, interp))
                continue
            if node not in jindex:
                warn("nonjoint", f"{cw}: channels on nodes outside the skeleton are ignored")
                continue
            width = 4 if path == "rotation" else 3
            times, values, interp = _sampler(doc, samplers[s], f"{where}.samplers[{s}]", cache, s, width,
                                             rotation=path == "rotation")
            k = jindex[node]
            if k in fold_trs:
                values = _fold_track(values, path, *fold_trs[k], interp)
            tracks.append(Track(k, path, times, values, interp))
        if not tracks and not morph:
            warn(f"empty{a}", f"{where} animates nothing in the skeleton; dropped")
            continue
        name = anim.get("name") if isinstance(anim.get("name"), str) and anim.get("name") else f"clip{a}"
        base, m = name, 1
        while name in names:
            name = f"{base}.{m:03d}"
            m += 1
        names.add(name)
        clips.append(Clip(name, tracks, morph))
    return clips


def _sampler(doc: Document, smp, where: str, cache: dict, s: int, width: int, rotation: bool = False):
    """(times (K,), values (K, width) or (K, 3, width) for CUBICSPLINE, interpolation) of
    sampler ``s``, read once per value width (``cache``)."""
    if not isinstance(smp, dict):
        raise doc.error(where, "must be an object")
    key = (s, width)
    if key in cache:
        return cache[key]
    interp = smp.get("interpolation", "LINEAR")
    if interp not in ("LINEAR", "STEP", "CUBICSPLINE"):
        raise doc.error(f"{where}.interpolation", f"{interp!r} is not LINEAR, STEP or CUBICSPLINE")
    times = read_accessor(doc, smp.get("input"), f"{where}.input", ("SCALAR",), FLOAT)[:, 0]
    if (times < 0).any():
        raise doc.error(f"{where}.input", "keyframe times must not be negative")
    if times.size and times.max() > limit("clip_seconds"):
        raise doc.error(f"{where}.input", f"a keyframe at {times.max():.4g} s is past the limit of "
                                          f"{limit('clip_seconds'):g} s (clips are resampled at 30 fps; "
                                          "SKINMIXER_LIMITS=clip_seconds=... raises it)")
    if times.size > 1 and (np.diff(times) <= 0).any():
        raise doc.error(f"{where}.input", "keyframe times must be strictly increasing")
    out = read_accessor(doc, smp.get("output"), f"{where}.output", ("SCALAR", "VEC3", "VEC4"), FLOAT,
                        NORMALIZABLE_INTS)
    k = times.size
    per = 3 if interp == "CUBICSPLINE" else 1
    flat = out.reshape(-1)
    if flat.size != k * per * width:
        raise doc.error(f"{where}.output", f"has {flat.size} values; {k} keys of {interp} need {k * per * width}")
    values = flat.reshape(k, per, width) if per == 3 else flat.reshape(k, width)
    if rotation:
        n = np.linalg.norm(values[:, 1] if per == 3 else values, axis=-1)
        if (n < 1e-6).any():
            raise doc.error(f"{where}.output", "contains a zero rotation quaternion")
        if per == 3:
            values = values.copy()
            values[:, 1] /= n[:, None]
        else:
            values = values / n[:, None]
    cache[key] = (times, values, interp)
    return cache[key]


def _fold_track(values, path, matrix, rot, scale, interp):
    """Re-express a root joint's track under a folded static similarity ``matrix``."""
    lin = matrix[:3, :3]
    v = np.array(values, dtype=np.float64)
    if path == "translation":
        if interp == "CUBICSPLINE":
            v = v @ lin.T
            v[:, 1] += matrix[:3, 3]
        else:
            v = v @ lin.T + matrix[:3, 3]
    elif path == "rotation":
        v = quat_mul(np.broadcast_to(rot, v.shape), v)
    else:
        v = v * scale
    return v
