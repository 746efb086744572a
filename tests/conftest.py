"""Shared fixtures: the real assets, the Khronos validator, Blender."""

from __future__ import annotations

import functools
import json
import os
import shutil
import subprocess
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
def mixed_sample(name: str):
    """``skinmixer.mix`` of ``sample_assets/<name>.mix.json``, computed once per session."""
    from skinmixer.pipeline import mix
    return mix(ROOT / "sample_assets" / f"{name}.mix.json")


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


def validate(*paths) -> list[dict]:
    """Khronos glTF-Validator reports (one dict per file).

    Skips when Node.js is absent; fails when Node is there but the validator is not
    installed (``npm ci`` in tools/validator), so CI cannot silently skip it.
    """
    if shutil.which("node") is None:
        pytest.skip("node not found: the Khronos glTF validator cannot run")
    if not (VALIDATOR / "node_modules" / "gltf-validator").exists():
        pytest.fail(f"gltf-validator is not installed: run `npm ci` in {VALIDATOR}")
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
