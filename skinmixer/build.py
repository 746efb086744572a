"""``skinmixer build``: the engine import hook - build many recipes, skipping unchanged ones.

A recipe is rebuilt only when the content hash of its recipe file, its input files and the
skinmixer version differs from the one recorded in ``DIR/.skinmixer-build.json`` (or its
outputs are missing). Failures are reported per recipe; the others still build. Where the
recipes are mixed (here, local processes, a Dask cluster) is :mod:`skinmixer.executors`.
"""

from __future__ import annotations

import hashlib
import json
import os
import re
from pathlib import Path

from . import __version__
from .errors import SkinmixerError
from .executors import Executor, build_one, run_dask, run_local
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


def _rel(path, out: Path) -> str:
    return Path(os.path.relpath(Path(path).resolve(), out.resolve())).as_posix()


def build(items: list[str], out_dir, jobs: int = 1, force: bool = False, progress=None,
          executor: Executor | None = None) -> dict:
    """Build recipes into ``out_dir``, ``jobs`` at once in local processes, or with
    ``executor`` (:mod:`skinmixer.executors`: local processes or a Dask cluster).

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
    if progress:                      # the recipes refused before any mix get their line too
        for r in summary["failed"]:
            progress(r)
    executor = executor or Executor("local", max(1, jobs))
    results = []
    if executor.kind == "dask" and todo:
        results = run_dask(todo, executor, progress)
    elif executor.workers > 1 and len(todo) > 1:
        results = run_local(todo, min(executor.workers, len(todo)), progress)
    else:
        for t in todo:
            results.append(build_one(t))
            if progress:
                progress(results[-1])
    order = {t[0]: k for k, t in enumerate(todo)}
    results.sort(key=lambda r: order[r["recipe"]])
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
