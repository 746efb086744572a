"""Generated sample characters and demo recipes (``sample_assets/``).

``python -m skinmixer.samples --out sample_assets`` (or ``skinmixer samples``) writes a
humanoid, a quadruped, a dolphin and a bird as glb files, plus demo recipes, the same
bytes on every run.
"""

from __future__ import annotations

import json
from pathlib import Path

from ..gltf import write

RECIPES = {
    "centaur": {
        "name": "centaur",
        "models": {"horse": {"path": "quadruped.glb", "scale": 1.6}, "human": {"path": "humanoid.glb"}},
        "actions": [{"op": "replace", "target": "horse:neck_01", "source": "human:spine_01"}],
        "animations": "all",
    },
    "mermaid": {
        "name": "mermaid",
        "models": {"fish": {"path": "dolphin.glb", "pose": {"body": [-90, 0, 0]}}, "human": {"path": "humanoid.glb"}},
        "actions": [{"op": "replace", "target": "fish:head", "source": "human:spine_01"}],
        "animations": "all",
    },
    "winged_humanoid": {
        "name": "winged_humanoid",
        # The wings swept 30 degrees back and raised 35, so that they leave the back instead
        # of lying along the arms.
        "models": {"human": {"path": "humanoid.glb"},
                   "bird": {"path": "bird.glb", "pose": {"wing_01.l": [0, 30, 35], "wing_01.r": [0, -30, -35]}}},
        "actions": [
            {"op": "attach", "target": "human:spine_03", "source": "bird:wing_01.l", "include_parent": True},
            {"op": "attach", "target": "human:spine_03", "source": "bird:wing_01.r", "include_parent": True},
        ],
        "animations": "all",
    },
    "humanoid_tail": {
        "name": "humanoid_tail",
        "models": {"human": {"path": "humanoid.glb"}, "dog": {"path": "quadruped.glb"}},
        "actions": [{"op": "attach", "target": "human:pelvis", "source": "dog:tail_01"}],
        "animations": "all",
    },
}


def generate(out_dir, sheet: str | None = None) -> list[Path]:
    """Write every sample glb and demo recipe into ``out_dir``; optionally a contact sheet PNG.

    Returns the paths written.
    """
    from .creatures import CREATURES

    out = Path(out_dir)
    out.mkdir(parents=True, exist_ok=True)
    written, models = [], []
    for name, make in CREATURES.items():
        model = make()
        models.append(model)
        path = out / f"{name}.glb"
        write(model, path, generator="skinmixer sample generator")
        written.append(path)
    for name, recipe in RECIPES.items():
        path = out / f"{name}.mix.json"
        path.write_text(json.dumps(recipe, indent=2) + "\n")
        written.append(path)
    if sheet:
        from .sheet import contact_sheet
        contact_sheet(models, sheet)
        written.append(Path(sheet))
    return written
