"""Joint picking: the bone nearest the cursor on screen (issue 21)."""

from __future__ import annotations

import numpy as np


def pick_joint(screen: np.ndarray, parents: np.ndarray, cursor, radius: float = 12.0, snap: float = 6.0) -> int:
    """The joint under ``cursor`` (x, y pixels): the joint whose point is nearest, where one is
    within ``snap`` pixels (a cursor on a joint also touches its children's bones); else, of
    the bones (a joint's segment to its parent; a root is its point) passing within
    ``radius`` pixels, the nearest. -1 when none is within reach.

    Parameters
    ----------
    screen : (J, 2) joint positions in pixels
    parents : (J,) parent index, -1 for a root
    """
    if not len(screen):
        return -1
    c = np.asarray(cursor, dtype=np.float64)
    a = screen
    b = np.where((parents >= 0)[:, None], screen[np.maximum(parents, 0)], screen)
    ab = b - a
    t = np.clip(((c - a) * ab).sum(1) / np.maximum((ab * ab).sum(1), 1e-12), 0.0, 1.0)
    d_bone = np.linalg.norm(a + t[:, None] * ab - c, axis=1)
    d_joint = np.linalg.norm(a - c, axis=1)
    if d_joint.min() <= snap:
        return int(np.argmin(d_joint))
    j = int(np.argmin(d_bone))
    return j if d_bone[j] <= radius else -1
