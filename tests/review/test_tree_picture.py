"""Tree pictures: a PNG of sensible size, never-evaluated nodes exactly those with count 0."""

import random

import pytest
from PIL import Image

from soldier_deap.arena import get_arena
from soldier_deap.engine import jit
from soldier_deap.engine.play import play
from soldier_deap.programs import sets
from soldier_deap.programs.files import load_behaviour
from soldier_deap.review.listing import is_parameter
from soldier_deap.review.tree_picture import MAX_PIXELS, draw_tree

BATTLES = 30 if jit.DISABLED else 300


@pytest.fixture(scope="module")
def arena():
    return get_arena("paper")


def check_png(path, info, tree, counts):
    with Image.open(path) as image:
        assert image.format == "PNG"
        assert image.size == info["pixels"]
        width, height = image.size
    assert 500 <= width <= MAX_PIXELS and 300 <= height <= MAX_PIXELS
    assert info["drawn"] == [i for i in range(len(tree)) if not is_parameter(tree[i])]
    if counts is not None:
        assert info["never"] == [i for i in info["drawn"] if counts[i] == 0]
    return width, height


@pytest.mark.parametrize("name", ["scout", "typed_scout", "wall_walker"])
def test_example_with_hit_counts(name, arena, tmp_path):
    behaviour = load_behaviour(name)
    _, counts = play(behaviour.tree, arena, seed=3, battles=BATTLES, hit_counts=True)
    path = tmp_path / f"{name}.png"
    info = draw_tree(behaviour.tree, counts, path, title=name)
    width, height = check_png(path, info, behaviour.tree, counts)
    assert info["never"]  # at least the unused ADF bodies
    assert not info["upright"] and width > height
    assert list(tmp_path.iterdir()) == [path]  # written atomically, no temporary left


def test_without_counts_and_a_tiny_tree(tmp_path):
    tree = load_behaviour("idle").tree
    path = tmp_path / "idle.png"
    info = draw_tree(tree, None, path)
    check_png(path, info, tree, None)
    assert info["never"] == []
    with pytest.raises(ValueError, match="hit counts"):
        draw_tree(tree, [1, 2], tmp_path / "bad.png")


def test_a_large_tree_stays_within_bounds(arena, tmp_path):
    pset = sets.get_pset("stack")
    rng = random.Random(3)
    tree = next(
        t for t in (sets.gen_program(pset, 7, 8, rng=rng) for _ in range(50))
        if 500 <= len(t) <= 2000
    )  # fmt: skip
    _, counts = play(tree, arena, seed=1, battles=BATTLES // 3, hit_counts=True)
    path = tmp_path / "large.png"
    info = draw_tree(tree, counts, path)
    width, height = check_png(path, info, tree, counts)
    assert info["upright"]  # labels turned up to fit one leaf a text line
    assert width >= 2000
