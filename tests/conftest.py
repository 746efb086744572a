"""Shared fixtures: the real assets, the Khronos validator, Blender."""

from __future__ import annotations

import contextlib
import functools
import json
import os
import shutil
import sys
import subprocess
import types
from pathlib import Path

import pytest
from real_mixes import REAL_MIXES  # noqa: F401  (re-exported to the tests)

ROOT = Path(__file__).resolve().parents[1]


def _find_assets() -> Path:
    """``$SKINMIXER_ASSETS``, else the nearest ``shared/assets`` beside the clone or above it."""
    if os.environ.get("SKINMIXER_ASSETS"):
        return Path(os.environ["SKINMIXER_ASSETS"])
    for up in ROOT.parents:
        if (up / "shared" / "assets").is_dir():
            return up / "shared" / "assets"
    return ROOT.parent / "shared" / "assets"


ASSETS = _find_assets()
VALIDATOR = ROOT / "tools" / "validator"
ASSET_NAMES = ["beetle_bot", "cesium_man", "fox", "mannequiny", "quadruped_robot", "rigged_figure",
               "rigged_simple", "robot_expressive", "simple_skin"]


def asset(name: str) -> Path:
    """Path of a real asset; skips the test (with the reason) when the folder is absent."""
    p = ASSETS / f"{name}.glb"
    if not p.exists():
        pytest.skip(f"real assets not found at {ASSETS} (set SKINMIXER_ASSETS)")
    return p


@functools.lru_cache(maxsize=None)
def mixed(name: str):
    """``skinmixer.mix`` of one of REAL_MIXES (every clip), computed once per session and
    shared by the tests that only read it."""
    from skinmixer.pipeline import mix
    return mix(real_mix(name))


@functools.lru_cache(maxsize=None)
def mixed_still(name: str):
    """``skinmixer.mix`` of one of tests/real_mixes.py ALL_MIXES with no clips (the surface,
    weights and report), computed once per session; skips without the real assets."""
    from real_mixes import ALL_MIXES
    from skinmixer.pipeline import mix
    models, actions = ALL_MIXES[name]
    for spec in models.values():
        asset(spec["path"][:-4])
    models = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
    return mix({"models": models, "actions": actions, "animations": "none", "name": name})


@functools.lru_cache(maxsize=None)
def mixed_sample(name: str):
    """``skinmixer.mix`` of ``sample_assets/<name>.mix.json``, computed once per session."""
    from skinmixer.pipeline import mix
    return mix(ROOT / "sample_assets" / f"{name}.mix.json")


# The sample mixes of the quick loop (-m "not slow"): the centaur, and the winged humanoid (two
# grafts); the other sample recipes are slow, as every real-asset mix is.
QUICK_SAMPLES = ("centaur", "winged_humanoid")


def sample_marks(name: str) -> tuple:
    """Marks of a test parameter that needs ``mixed_sample(name)``."""
    return () if name in QUICK_SAMPLES else (pytest.mark.slow,)


def real_mix(name: str) -> dict:
    """The recipe of one of REAL_MIXES, every clip completed; skips without the real assets."""
    models, actions = REAL_MIXES[name]
    for spec in models.values():
        asset(spec["path"][:-4])
    models = {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}
    return {"models": models, "actions": actions, "animations": "all", "name": name}


@pytest.fixture(params=ASSET_NAMES)
def any_asset(request) -> Path:
    return asset(request.param)


# Markers (registered in pyproject.toml) from what a test runs, so no test has to say it:
# calling the Khronos validator makes it `validator`, running Blender `blender` (and `slow`:
# about a second a start), rendering with moderngl `gpu`. `slow` is otherwise set where the
# tests are: the full real-asset mixes and whatever takes over about a second.
_MARK_BY_CALL = {"assert_valid": "validator", "validate": "validator", "_blender": "blender",
                 "_blender_many": "blender", "godot_import": "godot", "godot_run": "godot",
                 "godot_exe": "godot", "godot_export_pack": "godot",
                 "_ctx": "gpu", "contact_sheet": "gpu"}
_MARK_BY_FIXTURE = {"ctx": "gpu"}
_IMPLIES = {"blender": "slow", "godot": "slow"}


def _names_called(code) -> set[str]:
    """The global and attribute names a function's code (and its nested code) refers to."""
    names = set(code.co_names)
    for const in code.co_consts:
        if isinstance(const, types.CodeType):
            names |= _names_called(const)
    return names


def pytest_collection_modifyitems(config, items):
    for item in items:
        fn = getattr(item, "function", None)
        names = _names_called(fn.__code__) if fn is not None else set()
        marks = {m for n, m in _MARK_BY_CALL.items() if n in names}
        marks |= {m for f, m in _MARK_BY_FIXTURE.items() if f in getattr(item, "fixturenames", ())}
        marks |= {_IMPLIES[m] for m in marks if m in _IMPLIES}
        have = {m.name for m in item.iter_markers()}
        for m in sorted(marks - have):
            item.add_marker(m)


# CI sets SKINMIXER_STRICT_TOOLS=1: there, a test that would skip for a missing external tool
# (the validator, Blender, headless OpenGL, Xvfb) fails instead, so nothing is silently skipped.
STRICT_TOOLS = os.environ.get("SKINMIXER_STRICT_TOOLS") == "1"


def tool_missing(reason: str):
    """Skip for a missing external tool, with the reason (fail in strict mode)."""
    if STRICT_TOOLS:
        pytest.fail(f"required tool missing (SKINMIXER_STRICT_TOOLS=1): {reason}")
    pytest.skip(reason)


@functools.lru_cache(maxsize=None)
def _install_validator() -> str:
    """``npm ci`` in tools/validator, once per session where npm is there; '' when it worked,
    else why not."""
    if (VALIDATOR / "node_modules" / "gltf-validator").exists():
        return ""
    if shutil.which("npm") is None:
        return "npm not found: cannot install the Khronos glTF validator (tools/validator)"
    r = subprocess.run(["npm", "ci", "--no-audit", "--no-fund", "--loglevel=error"], cwd=VALIDATOR,
                       capture_output=True, text=True, timeout=600)
    if r.returncode or not (VALIDATOR / "node_modules" / "gltf-validator").exists():
        return f"`npm ci` in {VALIDATOR} failed (offline?): {(r.stderr or r.stdout).strip()[:200]}"
    return ""


def validate(*paths) -> list[dict]:
    """Khronos glTF-Validator reports (one dict per file).

    Installs the validator on first use (``npm ci`` in tools/validator) where npm is there;
    skips, saying why, where Node.js or the install is missing (fails under
    SKINMIXER_STRICT_TOOLS=1, as in CI).
    """
    if shutil.which("node") is None:
        tool_missing("node not found: the Khronos glTF validator cannot run")
    why = _install_validator()
    if why:
        tool_missing(why)
    r = subprocess.run(["node", str(VALIDATOR / "validate.js"), "--json", *map(str, paths)],
                       capture_output=True, text=True, timeout=300)
    if r.returncode == 2:
        pytest.fail(f"validator failed: {r.stderr}")
    return [json.loads(line) for line in r.stdout.splitlines() if line.strip()]


def assert_valid(*paths):
    """Zero validator errors for every file."""
    for rep in validate(*paths):
        errors = [m for m in rep["messages"] if m["severity"] == 0]
        assert rep["errors"] == 0, f"{rep['file']}: {errors[:5]}"


def pytest_terminal_summary(terminalreporter):
    """A line for the CI log: how many outputs Godot imported and checked, and the worst joint
    transform difference it saw (tests/godot_client.py)."""
    mod = sys.modules.get("godot_client")
    seen = getattr(mod, "GODOT_SUMMARY", None)
    if seen:
        worst = max(seen, key=lambda s: s[1]["worst"])
        terminalreporter.write_line(
            f"godot import check: {len(seen)} outputs imported by Godot 3 and compared (bones, clips, joints); worst "
            f"joint world-transform difference {worst[1]['worst']:.2e} ({worst[0]})")


@contextlib.contextmanager
def virtual_display(size: str = "1280x900x24"):
    """A display of a fresh Xvfb (its number picked by Xvfb itself) for the window tests:
    yields ":N"; skips without Xvfb or glfw (fails in strict mode)."""
    if shutil.which("Xvfb") is None:
        tool_missing("Xvfb not installed (apt-get install xvfb); .ci/run installs it")
    pytest.importorskip("glfw")
    # Xvfb writes its display number to the pipe once it accepts clients.
    ready, w = os.pipe()
    xvfb = subprocess.Popen(["Xvfb", "-displayfd", str(w), "-screen", "0", size, "-nolisten", "tcp"],
                            stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, pass_fds=(w,))
    os.close(w)
    try:
        with os.fdopen(ready) as f:
            number = f.readline().strip()
        assert number.isdigit(), f"Xvfb did not start (exit code {xvfb.poll()})"
        yield f":{number}"
    finally:
        xvfb.terminate()
        xvfb.wait(timeout=60)
