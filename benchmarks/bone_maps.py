"""Bone maps against the labelled set (tests/bone_map_labels.py): how many of the obvious
donor-to-receiver joint pairs across studios the plan gets right, per mix and in all, and
each miss, with the default method (the paper's criteria with the joints' names and sides) and
with ``bone_map.method: "paper"`` (not a test).

    python benchmarks/bone_maps.py [--json]

Needs ../shared/assets (or $SKINMIXER_ASSETS).
"""

import argparse
import json
import logging
import os
import sys
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
ASSETS = Path(os.environ.get("SKINMIXER_ASSETS", ROOT.parent / "shared" / "assets"))
sys.path.insert(0, str(ROOT / "tests"))
from bone_map_labels import LABELS  # noqa: E402


MODES = {"skinmixer": {}, "paper": {"method": "paper"}}     # recipe "bone_map" options


def score(name: str, mode: str = "skinmixer") -> tuple[int, int, list[str]]:
    """(right, labelled, misses as "donor joint -> got (expected ...)") for one mix, with the
    default method or the paper's."""
    from skinmixer.pipeline import plan_recipe
    models, actions, donor, labels = LABELS[name]
    rec = {"models": {k: dict(v, path=str(ASSETS / v["path"])) for k, v in models.items()}, "actions": actions,
           "animations": "none", "name": name, "bone_map": MODES[mode]}
    plan = plan_recipe(rec)
    target, _ = plan.bone_maps[donor]
    names = plan.models[donor].skeleton.names
    right, misses = 0, []
    for joint, expected in sorted(labels.items()):
        got = plan.skeleton.names[target[names.index(joint)]]
        if got in expected:
            right += 1
        else:
            misses.append(f"{joint} -> {got} (expected {' or '.join(sorted(expected))})")
    return right, len(labels), misses


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--json", action="store_true")
    args = ap.parse_args()
    logging.disable(logging.WARNING)
    out = {}
    for mode in MODES:
        total = [0, 0]
        out[mode] = {}
        for name in LABELS:
            r, n, misses = score(name, mode)
            total[0] += r
            total[1] += n
            out[mode][name] = {"right": r, "labelled": n, "misses": misses}
            if not args.json:
                print(f"{mode} {name}: {r}/{n}")
                for m in misses:
                    print(f"    {m}")
        out[mode]["total"] = {"right": total[0], "labelled": total[1], "share": round(total[0] / total[1], 3)}
        if not args.json:
            print(f"{mode} total: {total[0]}/{total[1]} = {total[0] / total[1]:.0%}")
    if args.json:
        print(json.dumps(out, indent=1))


if __name__ == "__main__":
    main()
