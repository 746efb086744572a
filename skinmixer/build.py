"""``skinmixer build``: the engine import hook - build many recipes, skipping unchanged ones.

A recipe is rebuilt only when the content hash of its recipe file, its input files and the
skinmixer version differs from the one recorded in ``DIR/.skinmixer-build.json`` (or its
outputs are missing). Failures are reported per recipe; the others still build.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

from . import __version__
from .errors import SkinmixerError
from .recipe import load_recipe

MANIFEST = ".skinmixer-build.json"


def find_recipes(items: list[str]) -> list[Path]:
    """Recipe files named, and ``*.mix.json`` files found (recursively) in named folders, sorted."""
    out = []
    for item in items:
        p = Path(item)
        if p.is_dir():
            out += sorted(p.rglob("*.mix.json"))
        elif p.exists():
            out.append(p)
        else:
            raise SkinmixerError(f"{item}: no such recipe file or folder")
    return sorted(dict.fromkeys(q.resolve() for q in out))


def recipe_key(path: Path) -> str:
    """Content hash of a recipe, its inputs and the tool version."""
    h = hashlib.sha256(__version__.encode())
    h.update(path.read_bytes())
    for spec in load_recipe(path).models.values():
        h.update(Path(spec.path).read_bytes())
    return h.hexdigest()


def _worker(task, conn) -> None:
    """One recipe in a child process; its result dict goes back on ``conn``. SIGTERM (the
    parent's, on Ctrl-C or its own SIGTERM) raises, so that a half-written output's
    temporary is removed on the way out; Ctrl-C is the parent's to handle."""
    import signal
    import sys

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(143))
    conn.send(_build_one(task))
    conn.close()


def _run_parallel(todo: list, jobs: int, progress=None, grace: float = 10.0) -> list[dict]:
    """Results of ``todo`` built by up to ``jobs`` child processes (one per recipe, spawned;
    each result sent back on its own pipe), in the order they finish.

    A plain process per recipe rather than a multiprocessing Pool: a Pool's terminate holds
    its task queue's lock and waits for its idle workers, which sit blocked on that lock and
    never see a SIGTERM that the kernel handed to another of their threads (a build hung for
    good 1 time in 4 under the signal tests). Here a signal in the parent sends SIGTERM to
    the running children, waits up to ``grace`` seconds for them to clean up, then kills
    the rest; nothing is shared, so nothing can deadlock.
    """
    import multiprocessing
    from multiprocessing.connection import wait
    ctx = multiprocessing.get_context("spawn")
    pending, running, results = list(todo), {}, []
    try:
        while pending or running:
            while pending and len(running) < jobs:
                task = pending.pop(0)
                here, there = ctx.Pipe(duplex=False)
                p = ctx.Process(target=_worker, args=(task, there), daemon=True)
                p.start()
                there.close()
                running[here] = (p, task)
            for conn in wait(list(running)):
                p, task = running.pop(conn)
                try:
                    r = conn.recv()
                except EOFError:          # the child died without a result
                    r = {"recipe": task[0], "ok": False, "kind": "internal",
                         "error": f"{task[0]}: the build process ended with exit code {p.exitcode}"}
                conn.close()
                p.join()
                results.append(r)
                if progress:
                    progress(r)
    except BaseException:
        # Ctrl-C or SIGTERM in the parent: the children end with it (each removes its
        # temporaries) instead of writing more outputs as orphans.
        import time
        procs = [p for p, _ in running.values()]
        for p in procs:
            p.terminate()
        end = time.monotonic() + grace
        for p in procs:
            p.join(max(0.0, end - time.monotonic()))
            if p.is_alive():
                p.kill()
                p.join()
        raise
    return results


def _rel(path, out: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), out.resolve())).as_posix()


def _build_one(args) -> dict:
    path, out_dir = Path(args[0]), Path(args[1])
    from .gltf import to_glb_bytes
    from .outputs import write_together
    from .pipeline import mix
    try:
        rec = load_recipe(path)
        result = mix(rec)
        glb = out_dir / f"{rec.name}.glb"
        rep = out_dir / f"{rec.name}.report.json"
        write_together({glb: to_glb_bytes(result.model), rep: json.dumps(result.report, indent=2).encode()})
        return {"recipe": str(path), "ok": True, "output": str(glb), "report": str(rep),
                "seconds": result.report["timings_s"]["total"],
                "warnings": [w["code"] for w in result.report["warnings"]]}
    except SkinmixerError as e:
        return {"recipe": str(path), "ok": False, "error": str(e), "kind": "input"}
    except Exception as e:    # an internal failure must not stop the other recipes
        return {"recipe": str(path), "ok": False, "error": f"{e.__class__.__name__}: {e}", "kind": "internal"}


def build(items: list[str], out_dir, jobs: int = 1, force: bool = False, progress=None) -> dict:
    """Build recipes into ``out_dir``.

    Returns
    -------
    {"built": [...], "skipped": [...], "failed": [...]} with one entry per recipe.
    """
    out = Path(out_dir)
    if out.exists() and not out.is_dir():
        raise SkinmixerError(f"--out-dir {out}: is a file; name a folder")
    try:
        out.mkdir(parents=True, exist_ok=True)
    except OSError as e:
        raise SkinmixerError(f"--out-dir {out}: cannot create it ({e.strerror})") from None
    manifest_path = out / MANIFEST
    manifest = _read_manifest(manifest_path)
    summary = {"built": [], "skipped": [], "failed": []}
    todo, keys, writers = [], {}, {}
    for path in find_recipes(items):
        try:
            key = recipe_key(path)
            name = load_recipe(path).name
        except (SkinmixerError, OSError) as e:
            summary["failed"].append({"recipe": str(path), "ok": False, "error": str(e), "kind": "input"})
            continue
        if not re.fullmatch(r"[^/\\\0:]+", name) or name in (".", "..") or name.startswith("."):
            summary["failed"].append({"recipe": str(path), "ok": False, "kind": "input",
                                      "error": f"{path}: name: {name!r} must be a plain file name (no folders, no "
                                               "leading dot): build writes DIR/<name>.glb"})
            continue
        inputs = {Path(s.path).resolve() for s in load_recipe(path).models.values()} | {path.resolve()}
        if (out / f"{name}.glb").resolve() in inputs or (out / f"{name}.report.json").resolve() in inputs:
            summary["failed"].append({"recipe": str(path), "ok": False, "kind": "input",
                                      "error": f"{path}: {out / (name + '.glb')} would overwrite one of its inputs"})
            continue
        if name in writers:
            raise SkinmixerError(f"{writers[name]} and {path} both write {out / (name + '.glb')} (their recipes' "
                                 "\"name\"); rename one")
        writers[name] = path
        # Manifest entries are relative to the output folder: a project moved with its
        # output folder rebuilds nothing.
        entry = manifest.get(_rel(path, out), {})
        if not force and entry.get("key") == key and (out / f"{name}.glb").exists():
            summary["skipped"].append({"recipe": str(path), "output": str(out / f"{name}.glb")})
            continue
        keys[str(path)] = key
        todo.append((str(path), str(out)))
    results = []
    if jobs > 1 and len(todo) > 1:
        results = _run_parallel(todo, min(jobs, len(todo)), progress)
        order = [t[0] for t in todo]
        results.sort(key=lambda r: order.index(r["recipe"]))
    else:
        for t in todo:
            results.append(_build_one(t))
            if progress:
                progress(results[-1])
    updates: dict[str, dict | None] = {}
    for r in results:
        if r["ok"]:
            summary["built"].append(r)
            updates[_rel(r["recipe"], out)] = {"key": keys[r["recipe"]], "output": _rel(r["output"], out)}
        else:
            summary["failed"].append(r)
            updates[_rel(r["recipe"], out)] = None
    _merge_manifest(manifest_path, updates)
    return summary


def _read_manifest(path: Path) -> dict:
    """The manifest's entries; {} where it is missing, unreadable or not an object (a build
    then rebuilds what it cannot vouch for)."""
    try:
        manifest = json.loads(path.read_text()) if path.exists() else {}
    except (ValueError, OSError):
        return {}
    return manifest if isinstance(manifest, dict) else {}


def _merge_manifest(path: Path, updates: dict) -> None:
    """Apply {recipe: entry, or None to drop it} to the manifest on disk, under an exclusive
    lock on a file beside it: two builds into one folder (different recipe sets, run at
    once) keep each other's entries. The manifest is re-read under the lock and replaced
    atomically."""
    from .outputs import write_together
    with open(path.with_name(f".{MANIFEST}.lock"), "a+") as lock:
        try:
            import fcntl
            fcntl.flock(lock.fileno(), fcntl.LOCK_EX)
        except ImportError:         # no POSIX locks (Windows): last writer wins, as before
            pass
        manifest = _read_manifest(path)
        for k, v in updates.items():
            if v is None:
                manifest.pop(k, None)
            else:
                manifest[k] = v
        write_together({path: json.dumps(manifest, indent=2, sort_keys=True).encode()})
