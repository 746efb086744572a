"""The paper's quick preview: the posed inputs' faces with presence >= 1/2, no fusion."""

from __future__ import annotations

import numpy as np

from .field import Samples
from .presence import model_presence
from .surface import Surface, assemble


def preview(plan) -> Surface:
    """The kept faces of every input on S_R, seams open - for iterating on a recipe.

    Whole-decided components go as decided; every other face stays when the mean presence
    of its corners is at least 1/2.
    """
    names = list(plan.order)
    models = [plan.models[n] for n in names]
    keep = []
    for n, m in zip(names, models):
        p = model_presence(m, plan.geometry[n], params=plan.recipe.fusion)
        keep.append(np.where(p.decided >= 0, p.decided == 1, p.face_presence().mean(axis=1) >= 0.5))
    pos, tris, fm, fs, vm, vs, _ = assemble(models, keep)
    V = np.vstack(pos)
    M = len(names)
    empty = Samples(np.zeros((M, len(V))), np.zeros((M, len(V))), -np.ones((M, len(V)), dtype=np.int64),
                    np.zeros((M, len(V), 3)))
    s = Surface(V, np.vstack(tris), names, np.concatenate(fm), np.concatenate(fs), np.concatenate(vm),
                np.concatenate(vs), empty)
    s.facts = {"preview": True, "timings_s": {}}
    return s
