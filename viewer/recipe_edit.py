"""Quick edits of a recipe from the viewer window: the donor's scale, pose and offset,
nudged in fixed steps and written back (issue 21). Plain JSON in, plain JSON out."""

from __future__ import annotations

import copy
import json
from pathlib import Path

SCALE_STEP = 1.05          # a scale nudge multiplies (or divides) by this
ANGLE_STEP = 15.0          # degrees per pose nudge
OFFSET_STEP = 0.01         # an offset nudge, as a fraction of the result's bounding-box diagonal


def editable_actions(data: dict) -> list[tuple[int, str, str]]:
    """(action index, donor model, donor joint) of the recipe's attach / replace actions: the
    grafts whose donor can be scaled, posed and moved."""
    out = []
    for i, a in enumerate(data.get("actions", [])):
        if isinstance(a, dict) and a.get("op") in ("attach", "replace") and isinstance(a.get("source"), str) \
                and ":" in a["source"]:
            model, joint = a["source"].split(":", 1)
            out.append((i, model, joint))
    return out


def _round(x: float) -> float:
    return float(f"{x:.6g}")


def nudge(data: dict, model: str, what: str, axis: int = 0, sign: int = 1, joint: str = "",
          current_scale: float | None = None, diagonal: float = 1.0) -> dict:
    """A copy of the recipe ``data`` with one step applied to ``model``:

    * ``scale``: times ``SCALE_STEP`` (``sign`` -1: divided); a scale of ``"auto"`` starts from
      ``current_scale``, the factor the mix gave it;
    * ``pose``: ``ANGLE_STEP`` degrees added to Euler component ``axis`` (0 x, 1 y, 2 z) of
      ``joint``'s pose rotation;
    * ``offset``: ``OFFSET_STEP`` x ``diagonal`` added to component ``axis`` of the offset.
    """
    out = copy.deepcopy(data)
    spec = out["models"][model]
    if what == "scale":
        base = spec.get("scale", 1.0)
        base = current_scale if base == "auto" else base
        base = 1.0 if not isinstance(base, (int, float)) else base
        spec["scale"] = _round(base * SCALE_STEP ** sign)
    elif what == "pose":
        pose = spec.setdefault("pose", {})
        rot = list(pose.get(joint, [0.0, 0.0, 0.0]))
        rot[axis] = _round(rot[axis] + sign * ANGLE_STEP)
        pose[joint] = rot
    elif what == "offset":
        off = list(spec.get("offset", [0.0, 0.0, 0.0]))
        off[axis] = _round(off[axis] + sign * offset_step(diagonal))
        spec["offset"] = off
    else:
        raise ValueError(f"unknown edit {what!r}")
    return out


def offset_step(diagonal: float) -> float:
    """The offset nudge for a result of bounding-box ``diagonal`` (3 significant digits)."""
    return float(f"{OFFSET_STEP * diagonal:.3g}")


def write_recipe(path, data: dict) -> None:
    """Write ``data`` to ``path`` in place of the recipe (a temporary, then a rename)."""
    from skinmixer.outputs import write_together
    write_together({Path(path): (json.dumps(data, indent=2) + "\n").encode()})
