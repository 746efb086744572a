"""Mixes no example or test pairs (not a test): heads, tails, limbs, taurs and removes across
the Quaternius characters and the older assets, each joint found by what its name says
(``skinmixer.joint_names.role``), as a new user would pick them. Each runs through the
command line with every clip; prints its exit code, time, bodies, junction faces and the
warnings it gave (issue 14: a mix that goes wrong must say so).

    python benchmarks/unseen_mixes.py [--jobs 2] [--out DIR] [NAME ...]

Needs ../shared/assets (or $SKINMIXER_ASSETS).
"""

import argparse
import json
import os
import subprocess
import sys
import tempfile
import time
from concurrent.futures import ThreadPoolExecutor
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
sys.path.insert(0, str(ROOT))
ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))
Q = "quaternius/"
CHARS = {"alpaca": Q + "Alpaca", "apato": Q + "Apatosaurus", "frog": Q + "Frog", "husky": Q + "Husky",
         "rat": Q + "Rat", "shark": Q + "Shark", "snake": Q + "Snake", "spider": Q + "Spider", "cyber": Q + "cyberpunk_Character",
         "plat": Q + "platformer_Character", "george": Q + "George", "raptor": Q + "Velociraptor", "beetle": "beetle_bot",
         "figure": "rigged_figure", "qrobot": "quadruped_robot", "mann": "mannequiny"}
# (name, receiver, donor or None, op, receiver joint's role, donor joint's role)
MIXES = [("alpaca_head_on_cyber", "cyber", "alpaca", "replace", "head", "head"),
         ("husky_head_on_plat", "plat", "husky", "replace", "head", "head"),
         ("rat_head_on_mann", "mann", "rat", "replace", "head", "head"),
         ("frog_head_on_george", "george", "frog", "replace", "head", "head"),
         ("raptor_head_on_cyber", "cyber", "raptor", "replace", "head", "head"),
         ("husky_tail_on_cyber", "cyber", "husky", "attach", "hips", "tail"),
         ("alpaca_tail_on_plat", "plat", "alpaca", "attach", "hips", "tail"),
         ("apato_tail_on_mann", "mann", "apato", "attach", "hips", "tail"),
         ("rat_tail_on_george", "george", "rat", "attach", "hips", "tail"),
         ("snake_tail_on_cyber", "cyber", "snake", "attach", "hips", "tail"),
         ("husky_leg_as_arm_cyber", "cyber", "husky", "replace", "upperarm", "thigh"),
         ("rat_leg_as_arm_plat", "plat", "rat", "replace", "upperarm", "thigh"),
         ("husky_taur_cyber", "husky", "cyber", "replace", "neck", "hips"),
         ("alpaca_taur_plat", "alpaca", "plat", "replace", "neck", "hips"),
         ("husky_taur_mann", "husky", "mann", "replace", "neck", "hips")] + \
    [(f"{a}_remove_{r}", a, None, "remove", r, None) for a in ("alpaca", "husky", "rat", "frog", "spider", "beetle")
     for r in ("thigh", "head")]


def joint(name: str, want: str) -> str | None:
    """The topmost joint of ``name``'s skeleton whose name says ``want`` (left side first)."""
    from skinmixer.gltf import read
    from skinmixer.joint_names import role, side
    sk = read(ASSETS / f"{CHARS[name]}.glb").skeleton
    alike = {"hips": ("hips", "spine"), "neck": ("neck", "head"), "upperarm": ("upperarm", "arm"),
             "thigh": ("thigh", "leg")}.get(want, (want,))
    for r in alike:
        found = [j for j, n in enumerate(sk.names) if role(n) == r and side(n) >= 0]
        if found:
            depth = [len(list(_ancestors(sk.parents, j))) for j in found]
            best = min(zip(depth, [side(sk.names[j]) == 0 for j in found], found))
            return sk.names[best[2]]
    return None


def _ancestors(parents, j):
    while parents[j] >= 0:
        j = parents[j]
        yield j


def recipe(name, receiver, donor, op, r_role, d_role) -> dict | None:
    models = {"r": {"path": str(ASSETS / f"{CHARS[receiver]}.glb")}}
    target = joint(receiver, r_role)
    if target is None:
        return None
    action = {"op": op, "target": f"r:{target}"}
    if donor:
        source = joint(donor, d_role)
        if source is None:
            return None
        models["d"] = {"path": str(ASSETS / f"{CHARS[donor]}.glb"), "scale": "auto"}
        action["source"] = f"d:{source}"
    return {"name": name, "models": models, "actions": [action], "animations": "all"}


def run(item, out: Path) -> dict:
    name, rec = item
    path = out / f"{name}.mix.json"
    path.write_text(json.dumps(rec))
    t = time.perf_counter()
    p = subprocess.run([sys.executable, "-m", "skinmixer", "--quiet", "mix", str(path), "-o", str(out / f"{name}.glb"),
                        "--report", str(out / f"{name}.report.json")], capture_output=True, text=True, cwd=ROOT)
    row = {"mix": name, "rc": p.returncode, "s": round(time.perf_counter() - t, 1), "error": p.stderr.strip()[-200:]}
    if p.returncode == 0:
        rep = json.loads((out / f"{name}.report.json").read_text())
        row.update(bodies=rep["mesh"]["bodies"], junction=rep["mesh"]["junction_faces"],
                   warnings=sorted({w["code"] for w in rep["warnings"]}), error="")
    return row


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("names", nargs="*")
    ap.add_argument("--jobs", type=int, default=2)
    ap.add_argument("--out", help="keep the recipes, glbs and reports here")
    args = ap.parse_args()
    out = Path(args.out) if args.out else Path(tempfile.mkdtemp(prefix="unseen_"))
    out.mkdir(parents=True, exist_ok=True)
    items = [(m[0], recipe(*m)) for m in MIXES if not args.names or m[0] in args.names]
    items = [(n, r) for n, r in items if r is not None]
    print("| mix | exit | s | bodies | junction faces | warnings |\n|---|---|---|---|---|---|")
    with ThreadPoolExecutor(args.jobs) as ex:
        for row in ex.map(lambda it: run(it, out), items):
            print(f"| {row['mix']} | {row['rc']} | {row['s']} | {row.get('bodies', '')} | {row.get('junction', '')} | "
                  f"{', '.join(row.get('warnings', [])) or row['error'] or '-'} |", flush=True)


if __name__ == "__main__":
    main()
