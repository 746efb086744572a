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
