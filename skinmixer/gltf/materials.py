"""The materials the scene's primitives use, with their textures, samplers and images,
copied and renumbered into one :class:`~skinmixer.model.Materials`.

Every index followed is checked; images come from a buffer view or a URI, their MIME type
guessed from the bytes where absent (an unusual type is carried through with a warning).
"""

from __future__ import annotations

import copy

from ..model import Image, Materials
from .document import Document, resolve_uri


def read_materials(doc: Document, mat_map: dict[int, int], warn) -> Materials:
    """The materials ``mat_map`` names ({document material: output index}), in output order.

    ``warn(key, message)`` logs a message once per key.
    """
    out = Materials()
    tex_map: dict[int, int] = {}
    img_map: dict[int, int] = {}
    smp_map: dict[int, int] = {}
    ext: set[str] = set()
    used = sorted(mat_map.items(), key=lambda kv: kv[1])
    for src, _ in used:
        mat = copy.deepcopy(doc.array("materials")[src])
        where = f"materials[{src}]"
        check_material(doc, mat, where)
        for info, ptr in _texture_infos(mat, where):
            t = info.get("index")
            tex = doc.get("textures", t, f"{ptr}.index")
            if t not in tex_map:
                tex_map[t] = len(out.textures)
                tcopy = copy.deepcopy(tex)
                if "sampler" in tcopy:
                    doc.get("samplers", tcopy["sampler"], f"textures[{t}].sampler")
                    s = tcopy["sampler"]
                    if s not in smp_map:
                        smp_map[s] = len(out.samplers)
                        out.samplers.append(copy.deepcopy(doc.array("samplers")[s]))
                    tcopy["sampler"] = smp_map[s]
                if "source" in tcopy:
                    i = tcopy["source"]
                    doc.get("images", i, f"textures[{t}].source")
                    if i not in img_map:
                        img_map[i] = len(out.images)
                        out.images.append(_image(doc, i, warn))
                    tcopy["source"] = img_map[i]
                ext.update(_extension_names(tcopy))
                out.textures.append(tcopy)
            info["index"] = tex_map[t]
        ext.update(_extension_names(mat))
        out.materials.append(mat)
    out.extensions = sorted(ext)
    return out


# The core material fields the stages read, with the glTF schema's ranges: (key, length or 0
# for a scalar, low, high). Everything else (extras of any JSON type, extensions) is carried.
_PBR_FACTORS = (("baseColorFactor", 4, 0.0, 1.0), ("metallicFactor", 0, 0.0, 1.0), ("roughnessFactor", 0, 0.0, 1.0))
_FACTORS = (("emissiveFactor", 3, 0.0, 1.0), ("alphaCutoff", 0, 0.0, float("inf")))
_TEXTURES = (("pbrMetallicRoughness", "baseColorTexture"), ("pbrMetallicRoughness", "metallicRoughnessTexture"),
             (None, "normalTexture"), (None, "occlusionTexture"), (None, "emissiveTexture"))


def check_material(doc: Document, mat: dict, where: str) -> None:
    """The schema of a material's core fields: objects where objects belong, factors of the
    right length, finite and in range, texture references with an integer ``index`` and
    ``texCoord``; a one-line error naming the field otherwise."""
    import math

    def factors(obj, ptr, table):
        for key, n, lo, hi in table:
            if key not in obj:
                continue
            v = obj[key]
            vals = v if n else [v]
            if (n and not (isinstance(v, list) and len(v) == n)) or not all(
                    isinstance(x, (int, float)) and not isinstance(x, bool) and math.isfinite(x) and lo <= x <= hi
                    for x in vals):
                shape = f"{n} numbers" if n else "a number"
                raise doc.error(f"{ptr}.{key}", f"must be {shape} in [{lo:g}, {hi:g}]")

    pbr = mat.get("pbrMetallicRoughness", {})
    if not isinstance(pbr, dict):
        raise doc.error(f"{where}.pbrMetallicRoughness", "must be an object")
    factors(pbr, f"{where}.pbrMetallicRoughness", _PBR_FACTORS)
    factors(mat, where, _FACTORS)
    for parent, key in _TEXTURES:
        obj, ptr = (pbr, f"{where}.pbrMetallicRoughness") if parent else (mat, where)
        if key not in obj:
            continue
        info = obj[key]
        if not isinstance(info, dict):
            raise doc.error(f"{ptr}.{key}", "must be an object")
        for field, required in (("index", True), ("texCoord", False)):
            v = info.get(field)
            if (v is None and required) or (v is not None and (not isinstance(v, int) or isinstance(v, bool) or v < 0)):
                raise doc.error(f"{ptr}.{key}.{field}", "must be a non-negative integer"
                                                         + (" (it is required)" if required and v is None else ""))
    for key in ("alphaMode",):
        if key in mat and mat[key] not in ("OPAQUE", "MASK", "BLEND"):
            raise doc.error(f"{where}.{key}", "must be OPAQUE, MASK or BLEND")
    if "doubleSided" in mat and not isinstance(mat["doubleSided"], bool):
        raise doc.error(f"{where}.doubleSided", "must be true or false")


def _image(doc: Document, i: int, warn) -> Image:
    img = doc.array("images")[i]
    where = f"images[{i}]"
    mime = doc.string(img, where, "mimeType")
    if "bufferView" in img:
        data, _ = doc.buffer_view(img["bufferView"], f"{where}.bufferView")
        data = bytes(data)
    elif "uri" in img:
        data = resolve_uri(doc, doc.base, f"{where}.uri", doc.string(img, where, "uri"), None)
    else:
        raise doc.error(where, "needs a uri or a bufferView")
    if mime is None:
        mime = "image/png" if data[:4] == b"\x89PNG" else "image/jpeg" if data[:2] == b"\xff\xd8" else None
    if mime not in ("image/png", "image/jpeg"):
        warn(f"mime{i}", f"{where} has MIME type {mime!r}; carried through as is")
    return Image(data, mime or "application/octet-stream", img.get("name") if isinstance(img.get("name"), str) else None)


def _texture_infos(obj, pointer: str):
    """Every textureInfo object (a ``*Texture`` field holding ``index``) inside a material."""
    stack = [(obj, pointer)]
    while stack:
        o, p = stack.pop()
        if isinstance(o, dict):
            for k, v in o.items():
                if k.endswith("Texture") and isinstance(v, dict) and "index" in v:
                    yield v, f"{p}.{k}"
                elif isinstance(v, (dict, list)):
                    stack.append((v, f"{p}.{k}"))
        elif isinstance(o, list):
            stack.extend((v, f"{p}[{i}]") for i, v in enumerate(o))


def _extension_names(obj) -> set[str]:
    out, stack = set(), [obj]
    while stack:
        o = stack.pop()
        if isinstance(o, dict):
            if isinstance(o.get("extensions"), dict):
                out.update(k for k in o["extensions"] if isinstance(k, str))
            stack.extend(o.values())
        elif isinstance(o, list):
            stack.extend(o)
    return out
