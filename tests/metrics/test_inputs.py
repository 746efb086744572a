"""The inputs' own report figures, found early on a thread (skinmixer.metrics.inputs)."""

import numpy as np

from conftest import mixed_sample
from skinmixer.metrics.animation import clip_stretches
from skinmixer.metrics.inputs import InputFigures
from skinmixer.metrics.mesh import input_topology


def test_the_thread_finds_what_the_functions_find():
    plan = mixed_sample("centaur").plan
    early, lazy = InputFigures(plan), InputFigures(plan, background=False)
    try:
        for n, m in plan.models.items():
            want = input_topology(m.mesh)
            for got in (early.topology([n])[0], lazy.topology([n])[0]):
                assert np.array_equal(got.tris, want.tris) and np.array_equal(got.edges, want.edges)
                assert got.non_manifold == want.non_manifold and np.array_equal(got.border, want.border)
                assert len(got.loops) == len(want.loops)
                assert all(np.array_equal(a, b) for a, b in zip(got.loops, want.loops))
            stretch = clip_stretches(m)            # its own weld and edge count
            assert stretch and all(early.stretch(n, c) == s == lazy.stretch(n, c) for c, s in stretch.items())
            assert early.most_stretch(n) == max(stretch.values())
        assert early.of(plan) and not early.of(mixed_sample("mermaid").plan)
    finally:
        early.close()
        lazy.close()


def test_without_clips_no_stretch_is_asked_and_close_drops_the_figures():
    plan = mixed_sample("centaur").plan
    f = InputFigures(plan, clips=False)
    name = next(iter(plan.models))
    assert f.topology([name])[0].tris.shape == plan.models[name].mesh.triangles.shape
    f.close()
    assert not f._done and not f._jobs
