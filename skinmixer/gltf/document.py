"""Hardened glTF container parsing: glb chunks, JSON, buffers and buffer views.

Nothing in the file is trusted: every length, offset and index is checked with Python
integers before use, declared sizes are compared with the bytes actually present
before anything is allocated, and every failure raises :class:`GltfError` naming the
file and the JSON location. (pygltflib is not used for reading: it validates nothing,
see shared/reference/anchors.md section D.)
"""

from __future__ import annotations

import base64
import binascii
import json
import math
import os
import re
import struct
from pathlib import Path

from ..errors import GltfError, UnsupportedError

GLB_MAGIC = 0x46546C67
CHUNK_JSON = 0x4E4F534A
CHUNK_BIN = 0x004E4942
MAX_FILE_BYTES = 1 << 31          # 2 GiB: far above any game character
MAX_JSON_BYTES = 1 << 27
# Extensions that only add material / texture data we carry through untouched, or
# that only widen accessor component types (which the accessor reader handles).
SUPPORTED_REQUIRED = re.compile(r"^(KHR_materials_\w+|KHR_texture_transform|KHR_mesh_quantization)$")


class Document:
    """A parsed glTF JSON plus the bytes of its buffers, with checked access helpers.

    Parameters
    ----------
    path : str, shown in every error message
    gltf : dict, the JSON root
    buffers : list of bytes-like, one per ``buffers[i]``
    """

    def __init__(self, path: str, gltf: dict, buffers: list):
        self.path = path
        self.json = gltf
        self.buffers = buffers
        self.base: Path | None = None   # folder of a .gltf, for its relative files
        self._arrays: dict[str, list] = {}   # top-level arrays already checked
        self.files: dict = {}                # external files read, by resolved path (read once)
        self.components_read = 0             # numbers read from accessors, against the budget

    # -- errors and typed field access -------------------------------------------------
    def error(self, pointer: str, message: str) -> GltfError:
        return GltfError(self.path, pointer, message)

    def array(self, name: str) -> list:
        """Top-level array ``name`` (empty if absent); each element must be an object."""
        if name in self._arrays:
            return self._arrays[name]
        value = self.json.get(name, [])
        if not isinstance(value, list):
            raise self.error(name, "must be an array")
        for i, item in enumerate(value):
            if not isinstance(item, dict):
                raise self.error(f"{name}[{i}]", "must be an object")
        self._arrays[name] = value
        return value

    def get(self, name: str, index, pointer: str) -> dict:
        """Element ``index`` of top-level array ``name``; ``pointer`` is where the index was read."""
        items = self.array(name)
        if not _is_int(index) or not 0 <= index < len(items):
            raise self.error(pointer, f"index {index!r} is not in {name} (which has {len(items)})")
        return items[index]

    def integer(self, obj: dict, pointer: str, key: str, default=None, minimum: int = 0,
                maximum: int | None = None) -> int:
        """Integer field ``obj[key]`` in [minimum, maximum]; required when ``default`` is None."""
        if key not in obj:
            if default is None:
                raise self.error(f"{pointer}.{key}", "is required")
            return default
        value = obj[key]
        if not _is_int(value):
            raise self.error(f"{pointer}.{key}", f"must be an integer, not {_short(value)}")
        if value < minimum or (maximum is not None and value > maximum):
            bound = f"[{minimum}, {maximum}]" if maximum is not None else f">= {minimum}"
            raise self.error(f"{pointer}.{key}", f"{value} is out of range {bound}")
        return value

    def string(self, obj: dict, pointer: str, key: str, default: str | None = None) -> str | None:
        if key not in obj:
            return default
        value = obj[key]
        if not isinstance(value, str):
            raise self.error(f"{pointer}.{key}", f"must be a string, not {_short(value)}")
        return value

    def numbers(self, obj: dict, pointer: str, key: str, length: int, default=None) -> list[float] | None:
        """Array of ``length`` finite numbers ``obj[key]``."""
        if key not in obj:
            return default
        value = obj[key]
        if not isinstance(value, list) or len(value) != length:
            raise self.error(f"{pointer}.{key}", f"must be an array of {length} numbers")
        for i, x in enumerate(value):
            if isinstance(x, bool) or not isinstance(x, (int, float)) or not math.isfinite(x):
                raise self.error(f"{pointer}.{key}[{i}]", f"must be a finite number, not {_short(x)}")
        return [float(x) for x in value]

    def index_list(self, obj: dict, pointer: str, key: str, collection: str) -> list[int]:
        """Array of indices into top-level ``collection``."""
        value = obj.get(key, [])
        if not isinstance(value, list):
            raise self.error(f"{pointer}.{key}", "must be an array")
        n = len(self.array(collection))
        for i, x in enumerate(value):
            if not _is_int(x) or not 0 <= x < n:
                raise self.error(f"{pointer}.{key}[{i}]", f"index {_short(x)} is not in {collection} (which has {n})")
        return list(value)

    # -- binary data ----------------------------------------------------------------------
    def buffer_view(self, index, pointer: str) -> tuple[memoryview, int]:
        """Bytes of ``bufferViews[index]`` and its byteStride (0 if absent)."""
        view = self.get("bufferViews", index, pointer)
        where = f"bufferViews[{index}]"
        buf_index = self.integer(view, where, "buffer")
        if buf_index >= len(self.buffers):
            raise self.error(f"{where}.buffer", f"index {buf_index} is not in buffers (which has {len(self.buffers)})")
        data = self.buffers[buf_index]
        offset = self.integer(view, where, "byteOffset", 0)
        length = self.integer(view, where, "byteLength", minimum=1)
        stride = self.integer(view, where, "byteStride", 0)
        if stride and not (4 <= stride <= 252 and stride % 4 == 0):
            raise self.error(f"{where}.byteStride", f"{stride} must be a multiple of 4 in [4, 252]")
        if offset + length > len(data):
            raise self.error(where, f"byteOffset {offset} + byteLength {length} runs past the end of "
                                    f"buffers[{buf_index}] ({len(data)} bytes)")
        return memoryview(data)[offset:offset + length], stride


def _is_int(x) -> bool:
    return isinstance(x, int) and not isinstance(x, bool)


def _short(x) -> str:
    text = json.dumps(x) if not isinstance(x, float) or math.isfinite(x) else str(x)
    return text if len(text) <= 40 else text[:37] + "..."


def _reject_constant(name: str):
    raise ValueError(f"{name} is not valid JSON")


def _parse_json(path: str, raw: bytes) -> dict:
    if raw.startswith(b"\xef\xbb\xbf"):
        raise GltfError(path, "", "JSON starts with a byte-order mark (not allowed by glTF)")
    try:
        text = raw.decode("utf-8")
    except UnicodeDecodeError as e:
        raise GltfError(path, "", f"JSON is not valid UTF-8 (byte {e.start})") from None
    try:
        root = json.loads(text, parse_constant=_reject_constant)
    except RecursionError:
        raise GltfError(path, "", "JSON is nested too deeply") from None
    except ValueError as e:
        raise GltfError(path, "", f"invalid JSON: {str(e).splitlines()[0]}") from None
    if not isinstance(root, dict):
        raise GltfError(path, "", "JSON root must be an object")
    return root


def _split_glb(path: str, data: bytes) -> tuple[dict, bytes | None]:
    """JSON and BIN chunk of a glb, every header field checked."""
    if len(data) < 12:
        raise GltfError(path, "", f"file is {len(data)} bytes, shorter than a glb header (12)")
    magic, version, length = struct.unpack_from("<III", data, 0)
    if magic != GLB_MAGIC:
        raise GltfError(path, "", "not a glb file (bad magic)")
    if version != 2:
        raise GltfError(path, "", f"glb version {version} is not supported (only 2)")
    if length != len(data):
        raise GltfError(path, "", f"glb header says {length} bytes but the file has {len(data)}")
    pos, chunks = 12, []
    while pos < length:
        if pos + 8 > length:
            raise GltfError(path, "", f"truncated chunk header at byte {pos}")
        clen, ctype = struct.unpack_from("<II", data, pos)
        if clen % 4:
            raise GltfError(path, "", f"chunk {len(chunks)} length {clen} is not a multiple of 4")
        if pos + 8 + clen > length:
            raise GltfError(path, "", f"chunk {len(chunks)} ({clen} bytes) runs past the end of the file")
        chunks.append((ctype, pos + 8, clen))
        pos += 8 + clen
    if not chunks or chunks[0][0] != CHUNK_JSON:
        raise GltfError(path, "", "the first glb chunk must be JSON")
    if chunks[0][2] == 0:
        raise GltfError(path, "", "the JSON chunk is empty")
    if chunks[0][2] > MAX_JSON_BYTES:
        raise GltfError(path, "", f"the JSON chunk is {chunks[0][2]} bytes (limit {MAX_JSON_BYTES})")
    bins = [c for c in chunks[1:] if c[0] == CHUNK_BIN]
    if sum(1 for c in chunks if c[0] == CHUNK_JSON) > 1:
        raise GltfError(path, "", "more than one JSON chunk")
    if len(bins) > 1:
        raise GltfError(path, "", "more than one BIN chunk")
    if bins and chunks[1][0] != CHUNK_BIN:
        raise GltfError(path, "", "the BIN chunk must directly follow the JSON chunk")
    # The JSON chunk is padded with spaces; padding is legal trailing JSON whitespace.
    root = _parse_json(path, data[chunks[0][1]:chunks[0][1] + chunks[0][2]])
    blob = data[bins[0][1]:bins[0][1] + bins[0][2]] if bins else None
    return root, blob


def _data_uri(doc_path: str, pointer: str, uri: str, declared: int) -> bytes:
    head, sep, payload = uri.partition(",")
    if not sep or ";base64" not in head:
        raise GltfError(doc_path, pointer, "data URI must be base64 encoded")
    # Refuse before decoding when the payload cannot hold the declared length.
    if declared > (len(payload) * 3) // 4:
        raise GltfError(doc_path, pointer, f"data URI holds about {(len(payload) * 3) // 4} bytes, "
                                           f"less than the declared {declared}")
    try:
        return base64.b64decode(payload, validate=True)
    except (binascii.Error, ValueError):
        raise GltfError(doc_path, pointer, "data URI is not valid base64") from None


def allowed_root(base: Path) -> Path:
    """The folder external files must lie in: the model's own, or ``$SKINMIXER_FILE_ROOT``
    where a studio keeps textures beside its model folders."""
    root = os.environ.get("SKINMIXER_FILE_ROOT")
    return Path(root).resolve() if root else base.resolve()


def _external(doc_path: str, base: Path | None, pointer: str, uri: str, declared: int | None,
              cache: dict | None = None) -> bytes:
    """Bytes of a relative external file next to a .gltf: never absolute, never network,
    never outside :func:`allowed_root` once percent-decoded and links resolved, a regular
    file only (no device, FIFO or /proc entry), each file read once (``cache``)."""
    import stat
    from urllib.parse import unquote
    if base is None:
        raise GltfError(doc_path, pointer, f"external file {_short(uri)} refused in a glb")
    name = unquote(uri)
    if (re.match(r"^[a-zA-Z][a-zA-Z0-9+.-]*:", uri) or uri.startswith(("/", "\\")) or name.startswith(("/", "\\"))
            or re.match(r"^[a-zA-Z]:", name) or "\0" in name):
        raise GltfError(doc_path, pointer, f"URI {_short(uri)} is absolute or remote; only relative files are read")
    try:
        target = (base / name).resolve()
    except (OSError, RuntimeError, ValueError):
        raise GltfError(doc_path, pointer, f"cannot read external file {_short(uri)}") from None
    root = allowed_root(base)
    if root != target and root not in target.parents:
        raise GltfError(doc_path, pointer, f"URI {_short(uri)} leaves the model's folder; only files inside "
                                           f"{root} are read (set SKINMIXER_FILE_ROOT to allow a wider folder)")
    if cache is not None and target in cache:
        return cache[target]
    try:
        st = os.stat(target)
    except OSError:
        raise GltfError(doc_path, pointer, f"cannot read external file {_short(uri)}") from None
    if not stat.S_ISREG(st.st_mode):
        raise GltfError(doc_path, pointer, f"external file {_short(uri)} is not a regular file")
    size = st.st_size
    if declared is not None and size < declared:
        raise GltfError(doc_path, pointer, f"external file {_short(uri)} has {size} bytes, "
                                           f"less than the declared {declared}")
    if size > MAX_FILE_BYTES:
        raise GltfError(doc_path, pointer, f"external file {_short(uri)} is too large ({size} bytes)")
    try:
        data = target.read_bytes()
    except OSError:
        raise GltfError(doc_path, pointer, f"cannot read external file {_short(uri)}") from None
    if cache is not None:
        cache[target] = data
    return data


def resolve_uri(doc: Document, base: Path | None, pointer: str, uri: str, declared: int | None) -> bytes:
    """Bytes behind a buffer or image URI (data URI, or a relative file beside a .gltf)."""
    if uri.startswith("data:"):
        return _data_uri(doc.path, pointer, uri, declared or 0)
    return _external(doc.path, base, pointer, uri, declared, doc.files)


def load_document(path) -> Document:
    """Read and check a .glb or .gltf container.

    Parameters
    ----------
    path : str or Path

    Returns
    -------
    Document with every buffer loaded and its declared length checked.
    """
    shown = str(path)
    p = Path(path)
    try:
        size = os.stat(p).st_size
        if not p.is_file():
            raise IsADirectoryError(shown)
    except FileNotFoundError:
        raise GltfError(shown, "", "file not found") from None
    except OSError as e:
        raise GltfError(shown, "", f"cannot read file ({e.__class__.__name__})") from None
    if size > MAX_FILE_BYTES:
        raise GltfError(shown, "", f"file is {size} bytes (limit {MAX_FILE_BYTES})")
    data = p.read_bytes()
    if data[:4] == struct.pack("<I", GLB_MAGIC):
        root, blob = _split_glb(shown, data)
        base = None
    elif p.suffix.lower() == ".glb":
        raise GltfError(shown, "", "not a glb file (bad magic)" if len(data) >= 4
                        else f"file is {len(data)} bytes, shorter than a glb header (12)")
    else:
        if len(data) > MAX_JSON_BYTES:
            raise GltfError(shown, "", f"JSON file is {len(data)} bytes (limit {MAX_JSON_BYTES})")
        root, blob, base = _parse_json(shown, data), None, p.parent
    return _check_root(Document(shown, root, []), blob, base)


def _check_root(doc: Document, blob: bytes | None, base: Path | None) -> Document:
    root = doc.json
    asset = root.get("asset")
    if not isinstance(asset, dict):
        raise doc.error("asset", "is required and must be an object")
    version = asset.get("version")
    if not isinstance(version, str) or not re.match(r"^2\.\d+$", version):
        raise doc.error("asset.version", f"{_short(version)} is not a glTF 2.x version")
    if "minVersion" in asset and asset["minVersion"] != "2.0":
        raise UnsupportedError(doc.path, "asset.minVersion", f"{_short(asset['minVersion'])} is not supported")
    required = root.get("extensionsRequired", [])
    if not isinstance(required, list):
        raise doc.error("extensionsRequired", "must be an array")
    for i, name in enumerate(required):
        if not isinstance(name, str) or not SUPPORTED_REQUIRED.match(name):
            raise UnsupportedError(doc.path, f"extensionsRequired[{i}]",
                                   f"extension {_short(name)} is required but not supported")
    for i, buf in enumerate(doc.array("buffers")):
        where = f"buffers[{i}]"
        declared = doc.integer(buf, where, "byteLength", minimum=1)
        uri = doc.string(buf, where, "uri")
        if uri is None:
            if i != 0 or blob is None:
                raise doc.error(f"{where}.uri", "is missing and there is no glb BIN chunk for it")
            data = blob
            if not declared <= len(data) <= declared + 3:
                raise doc.error(f"{where}.byteLength", f"{declared} does not match the BIN chunk ({len(data)} bytes)")
        else:
            data = resolve_uri(doc, base, f"{where}.uri", uri, declared)
            if len(data) < declared:
                raise doc.error(f"{where}.byteLength", f"{declared} is more than the {len(data)} bytes present")
        doc.buffers.append(data)
    doc.base = base
    return doc
