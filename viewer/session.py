"""A recipe open in the viewer (issue 21): its mixes run in a child process, first the fast
preview then the full mix, so the window never waits; with watching, a save of the recipe
or of an input starts them again. The window polls :meth:`MixSession.poll` once a frame."""

from __future__ import annotations

import json
import os
import re
import subprocess
import sys
import tempfile
from dataclasses import dataclass, field
from pathlib import Path

from skinmixer.gltf import read
from skinmixer.model import Model


@dataclass
class Result:
    """One finished mix: the model, ``kind`` ("preview" or "full"), the report's warnings
    (one line each) and the scales "auto" gave."""

    model: Model
    kind: str
    warnings: list[str] = field(default_factory=list)
    auto_scales: dict[str, float] = field(default_factory=dict)
    report: dict = field(default_factory=dict)


class MixSession:
    """Mix ``recipe`` in the background; ``watch``: again whenever it or an input changes.

    Each :meth:`poll` returns a new :class:`Result` when one is ready (else None); a failed
    mix leaves the last good result alone and sets ``error`` to the tool's one-line error.
    """

    def __init__(self, recipe, watch: bool = False, executable: list[str] | None = None):
        self.recipe = Path(recipe)
        self.watch = watch
        self.exe = executable or [sys.executable, "-m", "skinmixer"]
        self.tmp = Path(tempfile.mkdtemp(prefix="skinmixer-view-"))
        self.error = ""
        self.state = "idle"                 # "preview", "full" (running) or "idle"
        self.mixes = 0                      # mixes ended: a full result, or a failure at either step
        self.changes = 0                    # saves seen by the watch
        self.origins: dict[str, str] = {}    # output joint -> "model:joint" (from `skinmixer plan`)
        self._proc = None
        self._plan = None
        self._stamp = None
        self._checked = 0.0
        self._runs = 0
        self.start()

    # --- what is watched -------------------------------------------------------------------
    def _inputs(self) -> list[Path]:
        try:
            data = json.loads(self.recipe.read_text())
            paths = [m.get("path", "") for m in data.get("models", {}).values() if isinstance(m, dict)]
        except (OSError, ValueError, AttributeError):
            return []
        out = []
        for p in paths:
            if isinstance(p, str) and p:
                p = os.path.expandvars(p)
                out.append(Path(p) if os.path.isabs(p) else self.recipe.parent / p)
        return out

    def _current_stamp(self):
        stamp = []
        for p in [self.recipe, *self._inputs()]:
            try:
                st = p.stat()
                stamp.append((str(p), st.st_mtime_ns, st.st_size))
            except OSError:
                stamp.append((str(p), None, None))
        return stamp

    # --- the child process -----------------------------------------------------------------
    def start(self) -> None:
        """(Re)start: the preview first, then the full mix; the plan beside them."""
        self.stop()
        self._stamp = self._current_stamp()
        self._plan = subprocess.Popen([*self.exe, "--quiet", "plan", str(self.recipe), "--json"],
                                      stdout=subprocess.PIPE, stderr=subprocess.DEVNULL, text=True)
        self._launch("preview")

    def _launch(self, kind: str) -> None:
        self._runs += 1
        out = self.tmp / f"{kind}-{self._runs}.glb"
        args = [*self.exe, "mix", str(self.recipe), "-o", str(out), "--report", str(out.with_suffix(".json"))]
        if kind == "preview":
            args.append("--preview")
        self._out = out
        self._proc = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, text=True)
        self.state = kind

    def stop(self) -> None:
        for p in (self._proc, self._plan):
            if p is not None and p.poll() is None:
                p.kill()
                p.communicate()
        self._proc = self._plan = None
        self.state = "idle"

    def _poll_plan(self) -> None:
        if self._plan is None or self._plan.poll() is None:
            return
        out = self._plan.communicate()[0]
        if self._plan.returncode == 0:
            self.origins = {j["name"]: f"{j['origin'][0]['model']}:{j['origin'][0]['joint']}"
                            for j in json.loads(out)["joints"] if j.get("origin")}
        self._plan = None

    def poll(self) -> Result | None:
        """Once a frame: a finished mix's Result, or None."""
        import time
        now = time.monotonic()
        if self.watch and now - self._checked > 0.25:        # a few stats, four times a second
            self._checked = now
            if self._stamp != self._current_stamp():
                self.changes += 1
                self.start()
                return None
        self._poll_plan()
        if self._proc is None or self._proc.poll() is None:
            return None
        proc, kind, out = self._proc, self.state, self._out
        err = proc.stderr.read()
        proc.stderr.close()
        self._proc = None
        self.state = "idle"
        if kind == "full" or proc.returncode != 0:
            self.mixes += 1
        if proc.returncode != 0:
            lines = [x for x in err.splitlines() if x.startswith("skinmixer: error:")]
            self.error = (lines or err.strip().splitlines()[-1:] or [f"exit {proc.returncode}"])[-1]
            return None
        self.error = ""
        report = json.loads(out.with_suffix(".json").read_text())
        auto = {m: float(k) for m, k in re.findall(r"scale auto: (\S+) x ([0-9.eE+-]+)", err)}
        result = Result(read(out), kind, [w["message"] for w in report.get("warnings", [])], auto, report)
        if kind == "preview":
            self._launch("full")
        return result

    def close(self) -> None:
        self.stop()
        for p in self.tmp.glob("*"):
            p.unlink()
        self.tmp.rmdir()
