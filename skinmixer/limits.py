"""Budgets on what one file or one mix may cost, checked before anything is allocated
(issue 19: small hostile files that would take minutes or gigabytes).

The defaults are generous for real characters. A studio whose rigs need more sets
``SKINMIXER_LIMITS`` to comma-separated ``name=value`` pairs, e.g.
``SKINMIXER_LIMITS="clips=2000,frame_joints=4e6"``; an unknown name or a value that is not a
positive number is a one-line error.
"""

from __future__ import annotations

import os

from .errors import SkinmixerError

DEFAULTS = {
    "accessor_numbers": float(1 << 26),   # numbers in one accessor (0.5 GB as float64)
    "file_numbers": float(1 << 28),       # numbers read from one file in all (2 GB as float64)
    "clips": 512.0,
    "clip_seconds": 3600.0,               # an hour of keys: far beyond any game clip
    "nodes": 200_000.0,                   # a character has hundreds; a large scene tens of thousands
    "morph_targets": 1024.0,              # per mesh: ARKit faces use 52, a film head a few hundred
    "joints": float(1 << 16),
    "frame_joints": float(1 << 19),       # a clip resampled at 30 fps, frames x joints: 5 min of a
                                          # 60-joint rig (about 10 s and 1 GB of work at the limit)
}
_parsed: tuple[str, dict] | None = None


def limit(name: str) -> float:
    """The budget ``name`` (one of :data:`DEFAULTS`), with ``SKINMIXER_LIMITS`` applied."""
    global _parsed
    text = os.environ.get("SKINMIXER_LIMITS", "")
    if _parsed is None or _parsed[0] != text:
        values = dict(DEFAULTS)
        for item in filter(None, (x.strip() for x in text.split(","))):
            key, _, value = item.partition("=")
            key = key.strip()
            if key not in DEFAULTS:
                raise SkinmixerError(f"SKINMIXER_LIMITS: unknown budget {key!r} (known: {', '.join(DEFAULTS)})")
            try:
                v = float(value)
            except ValueError:
                v = float("nan")
            if not v > 0 or v == float("inf"):
                raise SkinmixerError(f"SKINMIXER_LIMITS: {key}={value.strip()!r} must be a positive number")
            values[key] = v
        _parsed = (text, values)
    return _parsed[1][name]


def over(name: str) -> str:
    """`` (limit L; SKINMIXER_LIMITS=name=... raises it)`` for a refusal message."""
    return f"the limit of {limit(name):g} (SKINMIXER_LIMITS={name}=... raises it)"
