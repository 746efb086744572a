"""Where ``skinmixer build`` runs its recipes: in this process, in local child processes
(``local:N``), or on a Dask distributed cluster (``dask://HOST:PORT``).

Every executor builds whole recipes (one mix is never split); the caller keeps the manifest,
the skipping and the summary. A recipe's failure is its result, never an exception.
"""

from __future__ import annotations

import json
import logging
import re
import tempfile
from dataclasses import dataclass, replace
from pathlib import Path

from . import __version__
from .errors import SkinmixerError
from .recipe import load_recipe


@dataclass(frozen=True)
class Executor:
    """``kind`` is "local" (``workers`` processes; 1: this process) or "dask" (``address``,
    a scheduler's ``tcp://HOST:PORT``); ``send_inputs`` ships the recipe and its input files
    to Dask workers as bytes instead of having them read the same paths."""

    kind: str = "local"
    workers: int = 1
    address: str = ""
    send_inputs: bool = False


def parse_executor(text: str | None, jobs: int = 1, send_inputs: bool = False) -> Executor:
    """The executor of ``--executor`` (``local:N`` or ``dask://HOST:PORT``), else of ``--jobs``."""
    if text and jobs != 1:
        raise SkinmixerError("--jobs: not with --executor (local:N sets the processes; a Dask cluster's workers "
                             "set the parallelism)")
    local = re.fullmatch(r"local:(\d+)", text or "")
    dask = re.fullmatch(r"dask://([^/\s:]+|\[[0-9a-fA-F:]+\]):(\d{1,5})", text or "")
    if send_inputs and not dask:
        raise SkinmixerError("--send-inputs: only with --executor dask://HOST:PORT")
    if not text:
        return Executor("local", max(1, jobs))
    if local and int(local.group(1)) >= 1:
        return Executor("local", int(local.group(1)))
    if dask and 0 < int(dask.group(2)) < 65536:
        return Executor("dask", address=f"tcp://{dask.group(1)}:{dask.group(2)}", send_inputs=send_inputs)
    raise SkinmixerError(f"--executor {text}: expected local:N (N >= 1) or dask://HOST:PORT")


# --- one recipe ------------------------------------------------------------------------------

class _Capture(logging.Handler):
    """The skinmixer log of a mix run in another process, kept to be replayed by the parent."""

    def __init__(self):
        super().__init__(logging.INFO)
        self.records = []

    def emit(self, record):
        self.records.append((record.name, record.levelno, record.getMessage()))


def mix_elsewhere(path: str, rec=None, input_paths: dict | None = None) -> tuple[dict, dict]:
    """``mix_outputs`` in a child process or on a worker: the skinmixer log is not printed
    there (nothing configured it: warnings would go to stderr bare, even under --quiet) but
    kept in the entry's "log", for :func:`replay_log` in the parent."""
    logger = logging.getLogger("skinmixer")
    capture = _Capture()
    saved = logger.handlers[:], logger.level, logger.propagate
    logger.handlers[:], logger.propagate = [capture], False
    logger.setLevel(logging.INFO)
    try:
        entry, outputs = mix_outputs(path, rec, input_paths)
    finally:
        logger.handlers[:], logger.propagate = saved[0], saved[2]
        logger.setLevel(saved[1])
    entry["log"] = capture.records
    return entry, outputs


def replay_log(entry: dict) -> dict:
    """Emit the log kept by :func:`mix_elsewhere` here, as this process is configured (level,
    format), each message prefixed with the recipe's file name; the entry without it."""
    for name, level, message in entry.pop("log", []):
        logging.getLogger(name).log(level, "%s: %s", Path(entry["recipe"]).name, message)
    return entry


def mix_outputs(path: str, rec=None, input_paths: dict | None = None) -> tuple[dict, dict]:
    """Mix one recipe: (its result entry, {".glb": bytes, ".report.json": bytes}); the
    outputs are {} when it failed, and the entry says why (``kind`` "input" or "internal").

    ``rec``: the recipe already loaded (with its inputs somewhere else than it names);
    ``input_paths``: {model: path} for the report, where the inputs were read from copies.
    """
    from .gltf import to_glb_bytes
    from .pipeline import mix
    try:
        rec = rec if rec is not None else load_recipe(path)
        result = mix(rec)
        for name, p in (input_paths or {}).items():
            result.report["inputs"][name]["path"] = p
        entry = {"recipe": str(path), "ok": True, "name": rec.name, "seconds": result.report["timings_s"]["total"],
                 "warnings": [w["code"] for w in result.report["warnings"]]}
        return entry, {".glb": to_glb_bytes(result.model),
                       ".report.json": json.dumps(result.report, indent=2).encode()}
    except SkinmixerError as e:
        return {"recipe": str(path), "ok": False, "error": str(e), "kind": "input"}, {}
    except Exception as e:    # an internal failure must not stop the other recipes
        return {"recipe": str(path), "ok": False, "error": f"{e.__class__.__name__}: {e}", "kind": "internal"}, {}


def write_outputs(entry: dict, outputs: dict, out_dir) -> dict:
    """Write a recipe's outputs as ``out_dir/<name>.glb`` and ``.report.json`` (renamed
    together); the entry with their paths."""
    from .outputs import write_together
    if not entry["ok"]:
        return entry
    name = entry["name"]
    files = {Path(out_dir) / f"{name}{suffix}": data for suffix, data in outputs.items()}
    write_together(files)
    glb, rep = (str(Path(out_dir) / f"{name}{s}") for s in (".glb", ".report.json"))
    return {"recipe": entry["recipe"], "ok": True, "output": glb, "report": rep, "seconds": entry["seconds"],
            "warnings": entry["warnings"], **({"log": entry["log"]} if "log" in entry else {})}


def build_one(task, elsewhere: bool = False) -> dict:
    """Build ``task`` = (recipe path, output folder) in this process (``elsewhere``: a child
    whose log goes back to its parent); its result entry."""
    entry, outputs = (mix_elsewhere if elsewhere else mix_outputs)(task[0])
    return write_outputs(entry, outputs, task[1])


# --- local child processes -------------------------------------------------------------------

def _child(task, conn) -> None:
    """One recipe in a child process; its result dict goes back on ``conn``. SIGTERM (the
    parent's, on Ctrl-C or its own SIGTERM) raises, so that a half-written output's
    temporary is removed on the way out; Ctrl-C is the parent's to handle."""
    import signal
    import sys

    signal.signal(signal.SIGINT, signal.SIG_IGN)
    # The pipeline (and libigl with it) is imported before SIGTERM raises: an exception raised
    # inside a native module's initialisation (igl builds Python enums there) aborts the
    # process with a C++ "terminate called" and a traceback. Until then SIGTERM just ends it,
    # which is safe: nothing has been written yet.
    from . import pipeline  # noqa: F401
    signal.signal(signal.SIGTERM, lambda signum, frame: sys.exit(143))
    conn.send(build_one(task, elsewhere=True))
    conn.close()


def run_local(todo: list, jobs: int, progress=None, grace: float = 10.0) -> list[dict]:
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
    from .outputs import stop_if_signalled
    ctx = multiprocessing.get_context("spawn")
    pending, running, results = list(todo), {}, []
    try:
        while pending or running:
            stop_if_signalled()       # a signal whose exception was lost still ends the build
            while pending and len(running) < jobs:
                task = pending.pop(0)
                here, there = ctx.Pipe(duplex=False)
                p = ctx.Process(target=_child, args=(task, there), daemon=True)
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
                results.append(replay_log(r))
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


# --- Dask distributed ------------------------------------------------------------------------

def _input_files(rec) -> dict[str, bytes]:
    """{path: bytes} of every file a recipe's models need: each model file and, for a .gltf,
    the files its buffers and images name by a relative uri."""
    files = {}
    for spec in rec.models.values():
        p = Path(spec.path)
        files[str(p)] = p.read_bytes()
        if p.suffix.lower() == ".gltf":
            try:
                doc = json.loads(files[str(p)])
            except ValueError:
                continue                  # the worker's reader says what is wrong with it
            for item in [*doc.get("buffers", []), *doc.get("images", [])]:
                uri = item.get("uri", "") if isinstance(item, dict) else ""
                if isinstance(uri, str) and uri and ":" not in uri and (p.parent / uri).is_file():
                    files[str(p.parent / uri)] = (p.parent / uri).read_bytes()
    return files


def dask_task(path: str, rec, files: dict | None = None) -> tuple[str, dict, dict]:
    """What a Dask worker runs for one recipe, parsed by the client (its paths resolved
    there, so a worker needs neither the recipe file nor the client's environment):
    (the worker's skinmixer version, entry, outputs). With ``files`` (shipped inputs), they
    are written to a temporary folder and the models are read from there; the report still
    names the client's paths."""
    if not files:
        return (__version__, *mix_elsewhere(path, rec))
    with tempfile.TemporaryDirectory(prefix="skinmixer-inputs-") as tmp:
        # One folder per source folder keeps a .gltf beside the files it names.
        folders = {d: Path(tmp) / str(k) for k, d in enumerate(sorted({str(Path(s).parent) for s in files}))}
        where = {}
        for src, data in sorted(files.items()):
            where[src] = folders[str(Path(src).parent)] / Path(src).name
            where[src].parent.mkdir(exist_ok=True)
            where[src].write_bytes(data)
        models = {n: replace(s, path=where[str(s.path)]) for n, s in rec.models.items()}
        return (__version__, *mix_elsewhere(path, replace(rec, models=models),
                                            {n: str(s.path) for n, s in rec.models.items()}))


def run_dask(todo: list, executor: Executor, progress=None) -> list[dict]:
    """Results of ``todo`` built on the Dask cluster at ``executor.address``, written here as
    they finish (the workers need no access to the output folder). A worker that dies is
    replaced and its recipe retried by the scheduler (up to its ``allowed-failures``); a
    recipe that keeps killing workers fails alone."""
    try:
        from distributed import Client, as_completed
    except ImportError:
        raise SkinmixerError("--executor dask://...: Dask is not installed (pip install 'skinmixer[dask]')") from None
    try:
        client = Client(executor.address, timeout="10s", set_as_default=False)
    except (OSError, TimeoutError) as e:
        raise SkinmixerError(f"--executor dask://{executor.address[6:]}: cannot reach the Dask scheduler ({e})") from None
    futures, results = {}, []
    try:
        for path, out in todo:
            try:
                rec = load_recipe(path)
                args = (path, rec, _input_files(rec)) if executor.send_inputs else (path, rec)
            except (SkinmixerError, OSError) as e:
                results.append({"recipe": path, "ok": False, "kind": "input", "error": str(e)})
                if progress:
                    progress(results[-1])
                continue
            # pure=False: a recipe submitted again (a rebuild) runs again.
            futures[client.submit(dask_task, *args, pure=False)] = (path, out)
        for fut in as_completed(list(futures), loop=client.loop):
            path, out = futures[fut]
            try:
                version, entry, outputs = fut.result()
            except Exception as e:      # KilledWorker and the like: the recipe, not the build, fails
                entry, outputs = {"recipe": path, "ok": False, "kind": "internal",
                                  "error": f"{path}: the Dask task failed ({e.__class__.__name__}: {e})"}, {}
                version = __version__
            if version != __version__:
                entry, outputs = {"recipe": path, "ok": False, "kind": "internal",
                                  "error": f"{path}: the Dask worker runs skinmixer {version}, this client "
                                           f"{__version__}: install the same version on both"}, {}
            results.append(replay_log(write_outputs(entry, outputs, out)))
            if progress:
                progress(results[-1])
        return results
    except BaseException:
        client.cancel(list(futures))
        raise
    finally:
        client.close()
