"""The inputs' own report figures (issue 17): their topology (:func:`.mesh.input_topology`)
and how far their own clips stretch them (:func:`.animation.clip_stretches`).

They depend on the plan alone, so :class:`InputFigures` can find them on a thread of their
own while the placement check, the weights and the completion run, and the report, which
would otherwise wait for them at its end, finds them ready. On the 922k-triangle centaur
they were 3.4 s of the report's 8 s. (Started with the fusion, they raised its peak memory
by 55 MB: its field is the mix's largest allocation.)
"""

from __future__ import annotations

from concurrent.futures import ThreadPoolExecutor

from ..model import Model
from .animation import clip_stretches
from .mesh import InputTopology, input_topology


class InputFigures:
    """The figures of every input of a plan, found on one background thread when
    ``background`` (numpy's sorts and products release the interpreter, so they overlap
    the stages that run meanwhile), else when first asked. ``clips``: whether the clips' stretches are wanted."""

    def __init__(self, plan, clips: bool = True, background: bool = True):
        self.models: dict[str, Model] = {n: plan.models[n] for n in plan.order}
        self._pool = ThreadPoolExecutor(1, thread_name_prefix="skinmixer-inputs") if background else None
        self._done: dict = {}
        self._jobs: dict = {}
        for n, m in self.models.items():
            self._add(("topology", n), input_topology, m.mesh)
        if clips:
            for n, m in self.models.items():
                self._add(("stretch", n), self._stretches, n)

    def _stretches(self, name: str) -> dict[str, float]:
        # The same welded edges as the topology's (queued before it on the one thread).
        return clip_stretches(self.models[name], self._get(("topology", name)).edges)

    def _add(self, key, fn, arg):
        self._jobs[key] = self._pool.submit(fn, arg) if self._pool else (fn, arg)

    def _get(self, key):
        if key not in self._done:
            job = self._jobs[key]
            self._done[key] = job.result() if self._pool else job[0](job[1])
        return self._done[key]

    def of(self, plan) -> bool:
        """Whether these are the figures of ``plan``'s very inputs (a re-plan makes new ones)."""
        return all(plan.models.get(n) is m for n, m in self.models.items())

    def topology(self, names: list[str]) -> list[InputTopology]:
        """The :class:`~.mesh.InputTopology` of each of the inputs ``names``."""
        return [self._get(("topology", n)) for n in names]

    def stretch(self, name: str, clip: str) -> float:
        """:func:`~.animation.mesh_stretch` of input ``name`` in its own clip ``clip``."""
        return self._get(("stretch", name))[clip]

    def most_stretch(self, name: str) -> float | None:
        """The largest stretch of input ``name`` over its own clips (None with no clips)."""
        s = self._get(("stretch", name))
        return max(s.values()) if s else None

    def close(self):
        """Stop the thread and drop the figures (once the report has them, or in a failed or
        stopped mix: what the thread has not started is dropped)."""
        if self._pool:
            self._pool.shutdown(wait=False, cancel_futures=True)
        self._done.clear()
        self._jobs.clear()
