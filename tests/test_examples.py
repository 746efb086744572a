"""examples/: the real-asset recipes of the tests as files a user can run, paths relative to
$SKINMIXER_ASSETS; they are the tests' own (tests/real_mixes.py) and they plan."""

import json

import pytest

from conftest import ASSETS, ROOT, asset
from real_mixes import GAME_MIXES, REAL_MIXES, SURFACE_MIXES
from skinmixer.pipeline import plan_recipe
from skinmixer.recipe import RecipeError, load_recipe

EXAMPLES = ROOT / "examples"
MIXES = {**REAL_MIXES, **SURFACE_MIXES, **GAME_MIXES}


def test_every_example_is_a_tested_mix():
    files = sorted(p.name[: -len(".mix.json")] for p in EXAMPLES.glob("*.mix.json"))
    assert files == sorted(MIXES)
    for name, (models, actions) in MIXES.items():
        d = json.loads((EXAMPLES / f"{name}.mix.json").read_text())
        assert d["actions"] == actions and d["name"] == name
        assert {k: dict(v, path=v["path"].replace("$SKINMIXER_ASSETS/", "")) for k, v in d["models"].items()} == models


def test_an_unset_assets_variable_is_a_clear_error(monkeypatch):
    monkeypatch.delenv("SKINMIXER_ASSETS", raising=False)
    with pytest.raises(RecipeError, match=r"models\.fox\.path: \$SKINMIXER_ASSETS is not set"):
        load_recipe(EXAMPLES / "centaur.mix.json")


@pytest.mark.slow
@pytest.mark.parametrize("name", sorted(MIXES))
def test_examples_plan(name, monkeypatch):
    asset("fox")
    monkeypatch.setenv("SKINMIXER_ASSETS", str(ASSETS))
    plan = plan_recipe(EXAMPLES / f"{name}.mix.json")
    assert plan.skeleton.n_joints > 0
