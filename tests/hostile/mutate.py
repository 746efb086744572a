"""Seeded mutations of glb files, for the fuzz test (tests/hostile/test_fuzz.py) and the long
campaign (benchmarks/fuzz.py).

``mutate(raw, seed)`` applies one to three mutations drawn from two families:

* JSON: a value anywhere in the glTF tree replaced (numbers by 0, -1, huge, tiny, float for
  int, index +-1, other types; strings by paths and URIs), a key deleted, an array entry
  dropped or repeated;
* binary: bits flipped or bytes overwritten in the BIN chunk, a float set to NaN / inf /
  1e38, header and chunk lengths changed, the file truncated.

The same ``raw`` and ``seed`` give the same bytes.
"""

from __future__ import annotations

import json
import random
import struct

NUMBERS = [0, -1, 1, 2, 3, 255, 65535, 2 ** 31, 2 ** 32 + 1, 2 ** 63, -2 ** 31, 1e300, -1e300, 1e-300, 0.5, 1e6,
           3e38, 5126, 5125, 5123, 5121, 5120, 34962, 34963]
STRINGS = ["", "x", "../../../../etc/passwd", "%2Fetc%2Fpasswd", "/proc/self/environ", "data:,", "data:;base64,@@",
           "MAT4", "VEC3", "SCALAR", "CUBICSPLINE", "STEP", "weights", "rotation", "translation", "scale", "\u0000",
           "BLEND", "image/png"]
OTHERS = [None, True, False, [], {}, [1, 2], {"a": 1}, [0.0] * 16]


def _paths(node, out, prefix=()):
    """Every (container, key) in a JSON tree, in a stable order."""
    items = node.items() if isinstance(node, dict) else enumerate(node) if isinstance(node, list) else ()
    for k, v in items:
        out.append((node, k))
        _paths(v, out, prefix + (k,))
    return out


def _new_value(rng: random.Random, old):
    r = rng.random()
    if isinstance(old, bool) or old is None or r < 0.1:
        return rng.choice(OTHERS + NUMBERS[:4] + STRINGS[:3])
    if isinstance(old, int):
        return rng.choice([old + 1, old - 1, old * 2 + 7, -old - 1] + NUMBERS) if r < 0.8 else float(old) + 0.5
    if isinstance(old, float):
        return rng.choice([old * 1e30, -old, 0.0, old + 1e-7, 1e300, -1e300, 3.5e38] + NUMBERS)
    if isinstance(old, str):
        return rng.choice(STRINGS + [old[::-1], old * 3])
    if isinstance(old, list):
        return rng.choice([old[:-1], old + old[-1:], old[::-1], [old], 0]) if old else rng.choice(OTHERS)
    return rng.choice(OTHERS)


def _mutate_json(g, rng: random.Random):
    paths = _paths(g, [])
    if not paths:
        return
    node, key = rng.choice(paths)
    r = rng.random()
    if r < 0.12 and isinstance(node, dict):
        del node[key]
    elif r < 0.2 and isinstance(node, list):
        if rng.random() < 0.5:
            del node[key]
        else:
            node.insert(key, node[key])
    else:
        node[key] = _new_value(rng, node[key])


def _split(raw: bytes):
    """(JSON dict, BIN bytes) of a well-formed glb, or None."""
    if len(raw) < 20 or raw[:4] != b"glTF":
        return None
    jlen, jtype = struct.unpack_from("<II", raw, 12)
    if jtype != 0x4E4F534A or 20 + jlen > len(raw):
        return None
    try:
        g = json.loads(raw[20:20 + jlen])
    except ValueError:
        return None
    rest = raw[20 + jlen:]
    binary = b""
    if len(rest) >= 8:
        blen, btype = struct.unpack_from("<II", rest, 0)
        if btype == 0x004E4942:
            binary = rest[8:8 + blen]
    return g, binary


def _join(g, binary: bytes) -> bytes:
    j = json.dumps(g, separators=(",", ":")).encode()
    j += b" " * (-len(j) % 4)
    body = struct.pack("<II", len(j), 0x4E4F534A) + j
    if binary:
        b = binary + b"\0" * (-len(binary) % 4)
        body += struct.pack("<II", len(b), 0x004E4942) + b
    return struct.pack("<III", 0x46546C67, 2, 12 + len(body)) + body


def _mutate_bin(binary: bytearray, rng: random.Random):
    if not binary:
        return
    r = rng.random()
    if r < 0.4:
        for _ in range(rng.randint(1, 8)):
            i = rng.randrange(len(binary))
            binary[i] ^= 1 << rng.randrange(8)
    elif r < 0.7:
        i = rng.randrange(0, len(binary) - 3, 4) if len(binary) > 4 else 0
        binary[i:i + 4] = struct.pack("<f", rng.choice([float("nan"), float("inf"), -float("inf"), 1e38, -1e38, 0.0]))
    else:
        i = rng.randrange(len(binary))
        n = min(rng.randint(1, 64), len(binary) - i)
        binary[i:i + n] = bytes(rng.choice([0, 255, rng.randrange(256)]) for _ in range(n))


def _mutate_raw(raw: bytearray, rng: random.Random) -> bytearray:
    r = rng.random()
    if r < 0.4:
        return raw[:rng.randrange(len(raw))]
    field = rng.choice([4, 8, 12, 16])          # version, length, JSON chunk length, JSON chunk type
    raw[field:field + 4] = struct.pack("<I", rng.choice([0, 1, 3, len(raw) + 4, len(raw) - 4, 2 ** 32 - 1, 0x004E4942]))
    return raw


def mutate(raw: bytes, seed: int) -> bytes:
    """A mutated copy of the glb bytes ``raw`` (see the module docstring)."""
    rng = random.Random(seed)
    parts = _split(raw)
    if parts is None or rng.random() < 0.1:
        return bytes(_mutate_raw(bytearray(raw), rng))
    g, binary = parts
    binary = bytearray(binary)
    for _ in range(rng.randint(1, 3)):
        if rng.random() < 0.7:
            _mutate_json(g, rng)
        else:
            _mutate_bin(binary, rng)
    return _join(g, bytes(binary))
