"""Command line: a thin layer over the Python API (contract 2 of ARCHITECTURE.md).

Exit codes: 0 success, 1 internal failure, 2 bad input or usage (one line on stderr,
never a traceback unless ``--debug``).
"""

from __future__ import annotations

import argparse
import json
import logging
import sys

from . import __version__
from .errors import SkinmixerError


class _ArgumentParser(argparse.ArgumentParser):
    def error(self, message):   # one line, exit 2 (argparse's default prints usage too)
        raise _UsageError(f"{self.prog}: {message}")


class _UsageError(Exception):
    pass


class _TextFormatter(logging.Formatter):
    def format(self, record):
        return f"skinmixer: {record.levelname.lower()}: {record.getMessage()}"


class _JsonFormatter(logging.Formatter):
    """One JSON object per line: ``level``, ``stage`` and ``seconds`` (null outside a
    finished stage), ``message`` (plain text, no padding)."""

    def format(self, record):
        return json.dumps({"level": record.levelname.lower(), "stage": getattr(record, "stage", None),
                           "seconds": getattr(record, "seconds", None),
                           "message": " ".join(record.getMessage().split())})   # the text's columns, unpadded


def _configure_logging(quiet: bool, fmt: str):
    handler = logging.StreamHandler(sys.stderr)
    handler.setFormatter(_JsonFormatter() if fmt == "json" else _TextFormatter())
    root = logging.getLogger("skinmixer")
    root.handlers[:] = [handler]
    root.setLevel(logging.ERROR if quiet else logging.INFO)
    root.propagate = False


def _cmd_info(args) -> int:
    from .gltf import read
    from .info import format_info, model_info

    info = model_info(read(args.model))
    print(json.dumps(info, indent=2) if args.json else format_info(info))
    return 0


def recipe_from_args(args):
    """The recipe named on the command line: a ``*.mix.json`` file, or the inline form."""
    from .recipe import RecipeError, inline_recipe, load_recipe

    inputs = args.inputs
    if len(inputs) == 1 and inputs[0].endswith(".json"):
        if args.replace or args.attach or args.remove or args.detach or args.scale:
            raise RecipeError("command line", "", "give either a recipe file or inline actions, not both")
        return load_recipe(inputs[0])
    if any(i.endswith(".json") for i in inputs):
        raise RecipeError("command line", "", "a recipe file must be the only input")
    return inline_recipe(inputs, args.replace, args.attach, args.remove, args.detach, args.include_parent, args.scale)


def _add_recipe_arguments(p):
    p.add_argument("inputs", nargs="+", metavar="RECIPE.mix.json | MODEL.glb ...",
                   help="a recipe file, or the models of an inline recipe (named by their file stems)")
    p.add_argument("--replace", action="append", default=[], metavar="M:J=M:J", help="inline: replace TARGET by SOURCE")
    p.add_argument("--attach", action="append", default=[], metavar="M:J=M:J", help="inline: attach SOURCE at TARGET")
    p.add_argument("--remove", action="append", default=[], metavar="M:J", help="inline: remove a subtree")
    p.add_argument("--detach", action="append", default=[], metavar="M:J", help="inline: keep only a subtree")
    p.add_argument("--include-parent", action="store_true", help="inline: fuse the source's parent instead")
    p.add_argument("--scale", action="append", default=[], metavar="M=S|auto", help="inline: scale a model")
    p.add_argument("--save-recipe", metavar="R.mix.json", help="also write the recipe (the inline form as a file)")


def check_output(path: str, flag: str, taken: dict):
    """The Path of an output the command may write: not empty, not a folder, in a folder
    that exists and is writable, and not ``taken`` (resolved path -> what it is: an input,
    the recipe, another output of the run). One-line exit 2 otherwise; nothing is written."""
    import os
    from pathlib import Path
    if not path or "\0" in path:
        raise SkinmixerError(f"{flag}: an output file name is required")
    out = Path(path)
    if out.is_dir():
        raise SkinmixerError(f"{flag} {out}: is a folder; name a file")
    parent = out.parent if str(out.parent) else Path(".")
    if not parent.is_dir():
        raise SkinmixerError(f"{flag} {out}: folder {parent} does not exist")
    if not os.access(parent, os.W_OK):
        raise SkinmixerError(f"{flag} {out}: folder {parent} is not writable")
    key = out.resolve()
    if key in taken:
        raise SkinmixerError(f"{flag} {out}: is {taken[key]}; refusing to overwrite it")
    taken[key] = f"the {flag} output"
    return out


def _save_recipe(args, recipe):
    """``--save-recipe``: the recipe's JSON, written atomically."""
    if args.save_recipe:
        from pathlib import Path
        from .outputs import write_together
        out = Path(args.save_recipe)
        write_together({out: (json.dumps(recipe.data, indent=2) + "\n").encode()})
        logging.getLogger("skinmixer").info("wrote %s", out)


def _cmd_plan(args) -> int:
    from .pipeline import plan_recipe
    from .plan import format_plan, plan_json

    recipe = recipe_from_args(args)
    _save_recipe(args, recipe)
    plan = plan_recipe(recipe)
    print(json.dumps(plan_json(plan), indent=2) if args.json else format_plan(plan))
    return 0


def _cmd_mix(args) -> int:
    from pathlib import Path

    from .gltf import to_glb_bytes
    from .pipeline import mix
    from .recipe import RecipeError

    recipe = recipe_from_args(args)
    if Path(args.output).suffix.lower() == ".gltf":
        raise RecipeError("command line", "-o", f"{args.output}: skinmixer writes binary glTF (one self-contained "
                          ".glb); name the output .glb")
    taken = {Path(s.path).resolve(): "one of the inputs" for s in recipe.models.values()}
    if recipe.origin not in ("command line", "<recipe>"):
        taken[Path(recipe.origin).resolve()] = "the recipe"
    out = check_output(args.output, "-o", taken)
    if args.report:
        check_output(args.report, "--report", taken)
    if args.save_recipe:
        check_output(args.save_recipe, "--save-recipe", taken)
    _save_recipe(args, recipe)
    log = logging.getLogger("skinmixer")
    def bar(step, done, total):            # a bar on the long steps, on a terminal only
        n = int(30 * done / total)
        sys.stderr.write(f"\r  {step:<8} [{'#' * n}{'.' * (30 - n)}] {done}/{total}")
        if done == total:
            sys.stderr.write("\r" + " " * 60 + "\r")
        sys.stderr.flush()
    on_terminal = not args.quiet and args.log_format == "text" and sys.stderr.isatty()
    result = mix(recipe, stage=lambda name, sec: log.info("%-10s %7.2f s", name, sec,
                                                          extra={"stage": name, "seconds": sec}),
                 preview=args.preview, progress=bar if on_terminal else None)
    from .outputs import write_together
    files = {out: to_glb_bytes(result.model)}
    if args.report:
        files[Path(args.report)] = json.dumps(result.report, indent=2).encode()
    write_together(files)
    st = result.report["mesh"]
    log.info("wrote %s: %d joints, %d vertices, %d faces (%d junction), %d clips%s",
             out, result.model.skeleton.n_joints, st["vertices"], st["faces"], st["junction_faces"],
             len(result.model.clips), " (preview: seams open)" if args.preview else
             f", open seam edges {st['open_seam_edges']}")
    return 3 if args.strict and result.report["warnings"] else 0


def _cmd_build(args) -> int:
    from .build import build
    from .executors import parse_executor

    log = logging.getLogger("skinmixer")

    def progress(r):
        if r["ok"]:
            log.info("built %s -> %s (%.1f s)%s", r["recipe"], r["output"], r["seconds"],
                     f", warnings: {', '.join(r['warnings'])}" if r["warnings"] else "",
                     extra={"stage": "build", "seconds": r["seconds"]})
        else:
            log.error("failed %s: %s", r["recipe"], r["error"])
    summary = build(args.inputs, args.out_dir, force=args.force, progress=progress,
                    executor=parse_executor(args.executor, args.jobs, args.send_inputs))
    for r in summary["skipped"]:
        log.info("unchanged %s", r["recipe"])
    log.info("%d built, %d unchanged, %d failed", len(summary["built"]), len(summary["skipped"]), len(summary["failed"]))
    print(json.dumps(summary, indent=2))
    if summary["failed"]:
        return 1 if any(f.get("kind") == "internal" for f in summary["failed"]) else 2
    return 3 if args.strict and any(r["warnings"] for r in summary["built"]) else 0


def _save_image(path, frames, fps: float = 15.0):
    """Write one image (PNG) or frames (animated GIF) atomically: a temporary file renamed."""
    from pathlib import Path

    from PIL import Image

    out = Path(path)
    imgs = [Image.fromarray(f) if not isinstance(f, Image.Image) else f for f in frames]
    gif = out.suffix.lower() == ".gif"
    tmp = out.with_name(f".{out.name}.tmp" + (".gif" if gif else ".png"))
    if gif:
        imgs[0].save(tmp, save_all=True, append_images=imgs[1:], duration=int(1000 / fps), loop=0)
    else:
        imgs[0].save(tmp)
    tmp.replace(out)


def _cmd_render(args) -> int:
    from pathlib import Path

    from .gltf import read

    try:
        from skinmixer_viewer import render_frames
    except ImportError as e:
        raise SkinmixerError(f"render needs the viewer extra (pip install 'skinmixer[viewer]'): {e}") from None
    taken = {Path(args.model).resolve(): "the model rendered"}
    check_output(args.output, "-o", taken)
    if args.fps <= 0 or args.fps > 240:
        raise SkinmixerError(f"--fps {args.fps:g}: must be in (0, 240]")
    if args.turntable is not None and not 1 <= args.turntable <= 360:
        raise SkinmixerError(f"--turntable {args.turntable}: must be 1 to 360 views")
    if not 1 <= args.frames <= 256:
        raise SkinmixerError(f"--frames {args.frames}: must be 1 to 256")
    if args.sequence and Path(args.sequence).exists() and not Path(args.sequence).is_dir():
        raise SkinmixerError(f"--sequence {args.sequence}: is a file; name a folder")
    model = read(args.model)
    clip, size, heat = _render_options(args, model)
    if clip is not None and (Path(args.output).suffix.lower() == ".gif" or args.sequence) \
            and clip.duration * args.fps > 10000:
        raise SkinmixerError(f"--fps {args.fps:g} over {clip.duration:.3g} s is more than 10000 frames")
    log = logging.getLogger("skinmixer")
    if args.turntable:
        _save_image(args.output, [_render_turntable(args, model, clip, size, heat)])
        log.info("wrote %s (turntable of %d views)", args.output, args.turntable)
        return 0
    out = Path(args.output)
    if out.suffix.lower() == ".gif" or args.sequence:
        if clip is None:
            raise SkinmixerError("an animated GIF or an image sequence needs --clip")
        frames = _render_clip_frames(args, model, clip, size, heat)
        if args.sequence:
            seq = Path(args.sequence)
            seq.mkdir(parents=True, exist_ok=True)
            for i, f in enumerate(frames):
                f.save(seq / f"{out.stem}_{i:04d}.png")
        _save_image(out, frames if out.suffix.lower() == ".gif" else frames[:1], args.fps)
        log.info("wrote %s (%d frames)", out, len(frames))
        return 0
    look = dict(skinning=args.skinning, yaw=args.yaw, pitch=args.pitch, skeleton=args.skeleton, heat_joint=heat)
    if args.time is not None and clip is not None:
        img = _renderer(model, size, args.mode).render(clip, args.time, **look)
    else:
        img = render_frames(model, clip, args.frames if clip is not None else 1, size, mode=args.mode, **look)
    _save_image(out, [img])
    log.info("wrote %s (%dx%d)", out, img.shape[1], img.shape[0])
    return 0


def _render_options(args, model):
    """What ``render`` draws: the clip (None: the rest pose), the (width, height) in pixels and the
    joint of the weight heat map (-1: none); bad names and sizes raise SkinmixerError."""
    clip = None
    if args.time is not None and not args.clip and not args.turntable:
        raise SkinmixerError("--time needs --clip (the rest pose has no time)")
    if args.clip:
        clip = model.clip(find_clip(args.clip, [c.name for c in model.clips], args.model))
    try:
        w, h = (int(x) for x in args.size.lower().split("x"))
        if not (16 <= w <= 8192 and 16 <= h <= 8192):
            raise ValueError
    except ValueError:
        raise SkinmixerError(f"--size {args.size!r} must be WxH between 16 and 8192") from None
    heat = -1
    if args.weights:
        if args.weights not in model.skeleton.names:
            from .recipe import suggest
            raise SkinmixerError(f"{args.model}: no joint {args.weights!r}{suggest(args.weights, model.skeleton.names)}")
        heat = model.skeleton.index(args.weights)
    return clip, (w, h), heat


def find_clip(name: str, names: list[str], where) -> str:
    """The clip ``name`` among ``names``, in either spelling (``fox.Run``, the output's, or
    ``fox:Run``, a recipe's; a bare ``Run`` where one clip ends with it); else an error
    suggesting the near names."""
    from .recipe import suggest

    for cand in (name, name.replace(":", ".", 1)):
        if cand in names:
            return cand
    tails = [n for n in names if n.split(".", 1)[-1] == name]
    if len(tails) == 1:
        return tails[0]
    # Near names among the full ones and among the clip names without their model prefix.
    import difflib
    bare = {n.split(".", 1)[-1]: n for n in names}
    close = (difflib.get_close_matches(name, names, n=3, cutoff=0.5)
             or [bare[b] for b in difflib.get_close_matches(name.split(".")[-1].split(":")[-1], list(bare), 3, 0.5)])
    hint = f"; did you mean {', '.join(repr(c) for c in close)}?" if close else suggest(name, names)
    raise SkinmixerError(f"{where}: no clip {name!r}{hint} (clips: {', '.join(names) or 'none'})")


def _renderer(model, size, mode: str):
    """A headless Renderer of ``size`` (width, height) drawing in ``mode`` (shaded or junction)."""
    from skinmixer_viewer import Renderer

    r = Renderer(model, size)
    if mode != "shaded":
        r.set_mode(mode)
    return r


def _render_turntable(args, model, clip, size, heat: int):
    """``--turntable N``: N views evenly spaced around the model, side by side: (H, N * W, 3) uint8."""
    import numpy as np

    r = _renderer(model, size, args.mode)
    t = args.time if args.time is not None else clip.start if clip is not None else 0.0
    return np.hstack([r.render(clip, t, args.skinning, args.yaw + 360.0 * i / args.turntable, args.pitch,
                               heat_joint=heat, skeleton=args.skeleton) for i in range(args.turntable)])


def _render_clip_frames(args, model, clip, size, heat: int):
    """Every frame of ``clip`` at ``--fps`` as PIL images, one camera framing them all."""
    import numpy as np
    from PIL import Image

    from .skinning import lbs

    r = _renderer(model, size, args.mode)
    times = np.arange(clip.start, clip.end + 1e-9, 1.0 / args.fps) if clip.duration > 0 else np.array([clip.start])
    pts = [lbs(model.mesh.positions, model.skin, r.matrices(clip, t)[0]) for t in times]
    # Root motion would walk out of a per-frame camera: frame the union of all poses.
    bounds = (np.min([p.min(0) for p in pts], axis=0), np.max([p.max(0) for p in pts], axis=0))
    return [Image.fromarray(r.render(clip, t, args.skinning, args.yaw, args.pitch, bounds=bounds,
                                     skeleton=args.skeleton, heat_joint=heat)) for t in times]


def _cmd_view(args) -> int:
    import tempfile
    from pathlib import Path

    from .gltf import read
    from .recipe import load_recipe

    try:
        from skinmixer_viewer.app import run
    except ImportError as e:
        raise SkinmixerError(f"view needs the viewer extra (pip install 'skinmixer[viewer]'): {e}") from None
    inline = args.replace or args.attach or args.remove or args.detach or len(args.inputs) > 1
    model = recipe = None
    if inline:
        # The window watches and edits a recipe file: the inline form's, saved.
        rec = recipe_from_args(args)
        recipe = args.save_recipe or str(Path(tempfile.mkdtemp(prefix="skinmixer-view-")) / f"{rec.name}.mix.json")
        args.save_recipe = recipe
        _save_recipe(args, rec)
    elif args.inputs[0].endswith(".json"):
        recipe = args.inputs[0]
        load_recipe(recipe)                    # a bad recipe is a one-line error before any window
        if args.save_recipe:
            raise SkinmixerError("--save-recipe: only with the inline form (models and actions on the command line)")
    else:
        model = read(args.inputs[0])
        if args.watch:
            raise SkinmixerError("--watch: only on a recipe (a glb is shown as it is)")
    try:
        script = json.loads(Path(args.script).read_text()) if args.script else None
    except (OSError, ValueError) as e:
        raise SkinmixerError(f"--script {args.script}: {e}") from None
    hooks = {"frame_log": args.frame_log, "shots": args.shots, "exit_after_mixes": args.exit_after_mixes,
             "record": args.record, "script": script}
    try:
        run(model, recipe, args.watch, max_frames=args.max_frames, screenshot=args.screenshot, hooks=hooks)
    except RuntimeError as e:
        raise SkinmixerError(str(e)) from None
    return 0


def _cmd_samples(args) -> int:
    from .samples import generate

    for path in generate(args.out, args.sheet):
        logging.getLogger("skinmixer").info("wrote %s", path)
    return 0


ENVIRONMENT = """environment:
  SKINMIXER_ASSETS     "$SKINMIXER_ASSETS/x.glb" in a recipe's paths is expanded from it
  SKINMIXER_FILE_ROOT  a .gltf may read buffers and images inside this folder, not only its own
  SKINMIXER_LIMITS     raise budgets, e.g. "clips=2000,frame_joints=4e6" (accessor_numbers,
                       file_numbers, clips, clip_seconds, nodes, morph_targets, joints, frame_joints)"""


def build_parser() -> argparse.ArgumentParser:
    p = _ArgumentParser(prog="skinmixer", description="Mix rigged, skinned, animated glb characters.",
                        formatter_class=argparse.RawDescriptionHelpFormatter, epilog=ENVIRONMENT)
    p.add_argument("--version", action="version", version=f"skinmixer {__version__}")
    # The global options work before or after the command name.
    common = argparse.ArgumentParser(add_help=False)
    for parser, default in ((p, None), (common, argparse.SUPPRESS)):
        parser.add_argument("--quiet", action="store_true", default=default or False, help="print only errors")
        parser.add_argument("--log-format", choices=["text", "json"], default=default or "text",
                            help="stderr message format")
        parser.add_argument("--debug", action="store_true", default=default or False,
                            help="show tracebacks of internal failures")
    sub = p.add_subparsers(dest="command", metavar="COMMAND", parser_class=_ArgumentParser)
    info = sub.add_parser("info", parents=[common], help="joint tree, clips and mesh statistics of a glb / gltf")
    info.add_argument("model", metavar="MODEL.glb")
    info.add_argument("--json", action="store_true", help="print JSON instead of text")
    info.set_defaults(run=_cmd_info)
    plan = sub.add_parser("plan", parents=[common], help="output skeleton and bone maps of a recipe (no geometry)")
    _add_recipe_arguments(plan)
    plan.add_argument("--json", action="store_true", help="print JSON instead of text")
    plan.set_defaults(run=_cmd_plan)
    mixp = sub.add_parser("mix", parents=[common], help="mix models into one rigged, skinned, animated glb")
    _add_recipe_arguments(mixp)
    mixp.add_argument("-o", "--output", required=True, metavar="OUT.glb", help="output glb (written atomically)")
    mixp.add_argument("--report", metavar="REPORT.json", help="also write the quality report")
    mixp.add_argument("--preview", action="store_true",
                      help="fast preview: the inputs' faces with presence >= 1/2, no fusion (seams open)")
    mixp.add_argument("--strict", action="store_true",
                      help="exit 3 when the report has warnings (the glb and report are still written)")
    mixp.set_defaults(run=_cmd_mix)
    bld = sub.add_parser("build", parents=[common], help="build many recipes, skipping unchanged ones (import hook)")
    bld.add_argument("inputs", nargs="+", metavar="RECIPE_OR_DIR")
    bld.add_argument("--out-dir", required=True, metavar="DIR")
    bld.add_argument("--jobs", type=int, default=1, help="recipes built in parallel (local processes)")
    bld.add_argument("--executor", metavar="local:N | dask://HOST:PORT",
                     help="where recipes are mixed: N local processes (as --jobs N), or the workers of a Dask "
                          "cluster (pip install 'skinmixer[dask]'); outputs and manifest are written here")
    bld.add_argument("--send-inputs", action="store_true",
                     help="with dask://: send each recipe's input files to the workers (no shared storage)")
    bld.add_argument("--force", action="store_true", help="rebuild even if nothing changed")
    bld.add_argument("--strict", action="store_true", help="exit 3 when a built recipe's report has warnings")
    bld.set_defaults(run=_cmd_build)
    rend = sub.add_parser("render", parents=[common], help="render a model headless to PNG (GPU LBS / DQS)")
    rend.add_argument("model", metavar="MODEL.glb")
    rend.add_argument("-o", "--output", required=True, metavar="OUT.png|OUT.gif",
                      help="a PNG, or an animated GIF of the whole clip")
    rend.add_argument("--clip", help="clip name (default: the rest pose)")
    rend.add_argument("--time", type=float, help="one frame at this time of the clip")
    rend.add_argument("--frames", type=int, default=1, help="N evenly spaced frames side by side (contact sheet)")
    rend.add_argument("--skinning", choices=["lbs", "dqs"], default="lbs")
    rend.add_argument("--size", default="512x512", metavar="WxH", help="size of each frame (default 512x512)")
    rend.add_argument("--yaw", type=float, default=35.0, help="camera turn about the up axis, degrees")
    rend.add_argument("--pitch", type=float, default=12.0, help="camera elevation, degrees")
    rend.add_argument("--mode", choices=["shaded", "junction"], default="shaded", help="junction: mixed faces in red")
    rend.add_argument("--skeleton", action="store_true", help="draw the skeleton over the mesh")
    rend.add_argument("--weights", metavar="JOINT", help="colour by the skin weights of this joint (heat map)")
    rend.add_argument("--turntable", type=int, metavar="N", help="N views around the model, side by side")
    rend.add_argument("--fps", type=float, default=15.0, help="frame rate of a GIF or image sequence (default 15)")
    rend.add_argument("--sequence", metavar="DIR", help="also write every frame of the clip as PNGs in DIR")
    rend.set_defaults(run=_cmd_render)
    view = sub.add_parser("view", parents=[common],
                          help="interactive window on a glb or a recipe: orbit, clips, LBS/DQS, pick joints, edit, re-mix")
    _add_recipe_arguments(view)
    view.add_argument("--watch", action="store_true", help="re-mix whenever the recipe or one of its inputs is saved")
    # Test and recording hooks: draw N frames then exit; a screenshot of the last; a log of
    # frames and events; a screenshot per full mix; exit after N mixes; every frame saved;
    # scripted input (skinmixer_viewer.script).
    view.add_argument("--max-frames", type=int, help=argparse.SUPPRESS)
    view.add_argument("--screenshot", help=argparse.SUPPRESS)
    view.add_argument("--frame-log", help=argparse.SUPPRESS)
    view.add_argument("--shots", help=argparse.SUPPRESS)
    view.add_argument("--exit-after-mixes", type=int, help=argparse.SUPPRESS)
    view.add_argument("--record", help=argparse.SUPPRESS)
    view.add_argument("--script", help=argparse.SUPPRESS)
    view.set_defaults(run=_cmd_view)
    samples = sub.add_parser("samples", parents=[common], help="write the generated sample characters and demo recipes")
    samples.add_argument("--out", default="sample_assets", metavar="DIR", help="output folder (default sample_assets)")
    samples.add_argument("--sheet", metavar="PNG", help="also render a contact sheet (needs the viewer extra)")
    samples.set_defaults(run=_cmd_samples)
    return p


def main(argv: list[str] | None = None) -> int:
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except _UsageError as e:
        print(str(e), file=sys.stderr)
        return 2
    except SystemExit as e:   # --help / --version
        return int(e.code or 0)
    if not getattr(args, "run", None):
        parser.print_help(sys.stderr)
        return 2
    _configure_logging(args.quiet, args.log_format)
    log = logging.getLogger("skinmixer")
    import signal
    from .outputs import Signalled, signalled as seen
    seen.clear()              # signals of this run: an exception they caused may be rewrapped

    def terminate(signum, frame):
        seen.append(signum)
        raise Signalled(signum)

    def interrupt(signum, frame):
        seen.append(signum)
        raise KeyboardInterrupt()

    def stopped(signum):
        log.error("terminated" if signum == signal.SIGTERM else "interrupted")
        return 143 if signum == signal.SIGTERM else 130
    try:
        previous = signal.signal(signal.SIGTERM, terminate)
        previous_int = signal.getsignal(signal.SIGINT)
        if previous_int is signal.default_int_handler:
            signal.signal(signal.SIGINT, interrupt)
        else:
            previous_int = None
    except ValueError:        # not the main thread (an embedding host): keep its handlers
        previous = previous_int = None
    try:
        rc = args.run(args)
        # A signal whose exception was swallowed where it landed: the writer refused, and
        # the exit says so rather than 0.
        return stopped(seen[0]) if seen else rc
    except Signalled as e:
        return stopped(e.signum)
    except SkinmixerError as e:
        log.error("%s", e)
        return 2
    except KeyboardInterrupt:
        return stopped(signal.SIGINT)
    except BrokenPipeError:
        # The reader went away (`skinmixer info X | head`): end quietly, as SIGPIPE would.
        import os
        os.dup2(os.open(os.devnull, os.O_WRONLY), sys.stdout.fileno())
        return 141
    except Exception as e:   # an internal failure: still one line unless --debug
        if seen:
            # The signal's exception raised inside a library that turned it into another
            # (numpy comparing structured arrays gives a TypeError): still the signal.
            return stopped(seen[0])
        if args.debug:
            raise
        log.error("internal error: %s: %s (rerun with --debug for details)", e.__class__.__name__, e)
        return 1
    finally:
        seen.clear()
        if previous is not None:
            signal.signal(signal.SIGTERM, previous)
        if previous_int is not None:
            signal.signal(signal.SIGINT, previous_int)


if __name__ == "__main__":
    sys.exit(main())
