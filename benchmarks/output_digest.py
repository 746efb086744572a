"""sha256 of the glb that every tested recipe writes (not a test): run it before and after a
refactoring and diff the two outputs; a changed digest is a changed output.

    python benchmarks/output_digest.py [--jobs N] [--out digests.json] [NAME ...]

Covers the real-asset mixes of tests/real_mixes.py (every clip completed) and the sample
recipes of sample_assets/. Needs ../shared/assets (or $SKINMIXER_ASSETS) for the real ones.
"""

import argparse
import hashlib
import json
import logging
import os
import sys
from concurrent.futures import ProcessPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
sys.path.insert(0, str(ROOT / "tests"))

from real_mixes import ALL_MIXES  # noqa: E402

ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))


def recipes() -> dict:
    out = {f"real:{name}": {"name": name, "animations": "all", "actions": actions,
                            "models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}}
           for name, (models, actions) in ALL_MIXES.items()}
    for p in sorted((ROOT / "sample_assets").glob("*.mix.json")):
        out[f"sample:{p.name[:-len('.mix.json')]}"] = str(p)
    return out


def digest(item):
    name, recipe = item
    logging.disable(logging.WARNING)
    from skinmixer import mix
    from skinmixer.gltf import to_glb_bytes
    return name, hashlib.sha256(to_glb_bytes(mix(recipe).model)).hexdigest()


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*", help="only these cases (e.g. real:centaur sample:mermaid)")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", type=Path)
    a = ap.parse_args()
    todo = {k: v for k, v in recipes().items() if not a.names or k in a.names}
    with ProcessPoolExecutor(a.jobs) as ex:
        result = dict(sorted(ex.map(digest, todo.items())))
    text = json.dumps(result, indent=1)
    print(text)
    if a.out:
        a.out.write_text(text + "\n")


if __name__ == "__main__":
    main()
