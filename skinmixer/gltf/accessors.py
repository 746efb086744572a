"""Hardened accessor decoding (glTF 2.0 section 3.6), sparse and strided included.

``read_accessor`` checks the accessor's type and component type against what the
caller accepts for its semantic, every byte range against its buffer view (in Python
integers, so no overflow), caps the element count before allocating, and rejects
NaN / Inf.
"""

from __future__ import annotations

import numpy as np

from .document import Document
from ..limits import limit, over

COMPONENTS = {  # componentType -> (numpy dtype, byte size)
    5120: (np.int8, 1), 5121: (np.uint8, 1), 5122: (np.int16, 2),
    5123: (np.uint16, 2), 5125: (np.uint32, 4), 5126: (np.float32, 4),
}
WIDTH = {"SCALAR": 1, "VEC2": 2, "VEC3": 3, "VEC4": 4, "MAT2": 4, "MAT3": 9, "MAT4": 16}
NAMES = {5120: "BYTE", 5121: "UNSIGNED_BYTE", 5122: "SHORT", 5123: "UNSIGNED_SHORT",
         5125: "UNSIGNED_INT", 5126: "FLOAT"}
MAX_ELEMENTS = 1 << 26    # 67 M elements per accessor: far above a 10 M vertex cap
FLOAT = (5126,)
INTS = (5121, 5123, 5125)
# Integer component-type groups of the vertex and animation accessors (glTF normalizes
# only 8 and 16 bit integers, signed or not).
NORMALIZABLE_INTS = (5120, 5121, 5122, 5123)   # BYTE, UNSIGNED_BYTE, SHORT, UNSIGNED_SHORT
U8_U16 = (5121, 5123)                          # UNSIGNED_BYTE, UNSIGNED_SHORT
I8_I16 = (5120, 5122)                          # BYTE, SHORT: signed values (normals, deltas)


def _normalized_to_float(a: np.ndarray, ctype: int) -> np.ndarray:
    # glTF's normalized integer mapping: unsigned c / max, signed max(c / max, -1).
    if ctype in (5121, 5123, 5125):
        return a.astype(np.float64) / float(np.iinfo(COMPONENTS[ctype][0]).max)
    return np.maximum(a.astype(np.float64) / float(np.iinfo(COMPONENTS[ctype][0]).max), -1.0)


def _strided(doc: Document, view_index, pointer: str, offset: int, count: int, width: int,
             ctype: int, require_stride_ok: bool = True) -> np.ndarray:
    """(count, width) array of components read from a buffer view, bounds-checked."""
    dtype, size = COMPONENTS[ctype]
    data, stride = doc.buffer_view(view_index, f"{pointer}.bufferView")
    elem = size * width
    if not require_stride_ok:
        stride = 0
    step = stride or elem
    if stride and stride < elem:
        raise doc.error(pointer, f"bufferView byteStride {stride} is smaller than an element ({elem} bytes)")
    if offset % size:
        raise doc.error(f"{pointer}.byteOffset", f"{offset} is not a multiple of the component size {size}")
    end = offset + (count - 1) * step + elem
    if end > len(data):
        raise doc.error(pointer, f"byteOffset {offset} + {count} elements of stride {step} need {end} bytes "
                                 f"but the bufferView has {len(data)}")
    raw = np.frombuffer(data, dtype=np.uint8, count=end - offset, offset=offset)
    if step == elem:
        return np.frombuffer(raw.tobytes(), dtype=np.dtype(dtype).newbyteorder("<")).reshape(count, width)
    rows = np.lib.stride_tricks.as_strided(raw, shape=(count, elem), strides=(step, 1))
    return np.frombuffer(rows.tobytes(), dtype=np.dtype(dtype).newbyteorder("<")).reshape(count, width)


def read_accessor(doc: Document, index, pointer: str, types: tuple[str, ...],
                  components: tuple[int, ...], normalized: tuple[int, ...] = (),
                  as_float: bool = True, finite: bool = True) -> np.ndarray:
    """Decode ``accessors[index]``.

    Parameters
    ----------
    doc : Document
    index : the accessor index as read from JSON (checked here)
    pointer : where the index was read, for error messages
    types : accepted accessor types, e.g. ``("VEC3",)``
    components : accepted componentTypes when not normalized
    normalized : componentTypes accepted with ``normalized: true``
    as_float : return float64 (normalized ints mapped to [0, 1] / [-1, 1]); else int64
    finite : a float NaN or infinity is an error; else it is returned for the caller to mend

    Returns
    -------
    (count, width) ndarray, float64 or int64.
    """
    acc = doc.get("accessors", index, pointer)
    where = f"accessors[{index}]"
    ctype = doc.integer(acc, where, "componentType")
    if ctype not in COMPONENTS:
        raise doc.error(f"{where}.componentType", f"{ctype} is not a glTF component type")
    atype = acc.get("type")
    if not isinstance(atype, str) or atype not in WIDTH:
        raise doc.error(f"{where}.type", f"{atype!r} is not a glTF accessor type")
    norm = acc.get("normalized", False)
    if not isinstance(norm, bool):
        raise doc.error(f"{where}.normalized", "must be a boolean")
    if atype not in types:
        raise doc.error(f"{where}.type", f"{atype} is not allowed here (expected {' or '.join(types)}; used by {pointer})")
    allowed = normalized if norm else components
    if ctype not in allowed:
        kind = "normalized " if norm else ""
        raise doc.error(f"{where}.componentType", f"{kind}{NAMES[ctype]} is not allowed here (used by {pointer})")
    count = doc.integer(acc, where, "count", minimum=1)
    width = WIDTH[atype]
    if count > MAX_ELEMENTS:
        raise doc.error(f"{where}.count", f"{count} exceeds the limit of {MAX_ELEMENTS} elements")
    # Budgets counted in components, before allocating: an accessor with no bufferView is
    # legal (zeros) and costs nothing in the file, everything once read.
    if count * width > limit("accessor_numbers"):
        raise doc.error(f"{where}.count", f"{count} x {width} components exceed {over('accessor_numbers')} "
                                          "per accessor")
    doc.components_read += count * width
    if doc.components_read > limit("file_numbers"):
        raise doc.error(f"{where}.count", f"the file's accessors hold over {limit('file_numbers'):g} components in "
                                          f"all: more than a game character needs (a memory bomb?; "
                                          f"{over('file_numbers')})")
    if atype.startswith("MAT") and ctype != 5126:
        raise doc.error(f"{where}.componentType", "matrix accessors must be FLOAT")
    offset = doc.integer(acc, where, "byteOffset", 0)
    if "bufferView" in acc:
        out = _strided(doc, acc["bufferView"], where, offset, count, width, ctype)
    else:
        if offset:
            raise doc.error(f"{where}.byteOffset", "is set but there is no bufferView")
        out = np.zeros((count, width), dtype=COMPONENTS[ctype][0])
    if "sparse" in acc:
        out = out.copy()
        _apply_sparse(doc, acc["sparse"], f"{where}.sparse", out, ctype, count, width)
    if ctype == 5126:
        bad = ~np.isfinite(out)
        if bad.any() and finite:
            row = int(np.argwhere(bad)[0][0])
            raise doc.error(where, f"element {row} is NaN or infinite")
        return out.astype(np.float64)
    if as_float:
        return _normalized_to_float(out, ctype) if norm else out.astype(np.float64)
    return out.astype(np.int64)


def _apply_sparse(doc: Document, sparse, where: str, out: np.ndarray, ctype: int, count: int, width: int):
    if not isinstance(sparse, dict):
        raise doc.error(where, "must be an object")
    n = doc.integer(sparse, where, "count", minimum=1)
    if n > count:
        raise doc.error(f"{where}.count", f"{n} is larger than the accessor count {count}")
    idx = sparse.get("indices")
    val = sparse.get("values")
    if not isinstance(idx, dict) or not isinstance(val, dict):
        raise doc.error(where, "needs indices and values objects")
    ictype = doc.integer(idx, f"{where}.indices", "componentType")
    if ictype not in INTS:
        raise doc.error(f"{where}.indices.componentType", f"{ictype} must be an unsigned integer type")
    indices = _strided(doc, idx.get("bufferView"), f"{where}.indices",
                       doc.integer(idx, f"{where}.indices", "byteOffset", 0), n, 1, ictype,
                       require_stride_ok=False)[:, 0].astype(np.int64)
    if (indices >= count).any():
        raise doc.error(f"{where}.indices", f"index {int(indices.max())} is not below the accessor count {count}")
    if n > 1 and (np.diff(indices) <= 0).any():
        raise doc.error(f"{where}.indices", "must be strictly increasing")
    values = _strided(doc, val.get("bufferView"), f"{where}.values",
                      doc.integer(val, f"{where}.values", "byteOffset", 0), n, width, ctype,
                      require_stride_ok=False)
    out[indices] = values
