"""The public entry points: chunks, index splits, play_many, tally, threads, validation."""

import random
import tracemalloc

import numpy as np
import pytest

from soldier_deap import contexts
from soldier_deap.arena import get_arena
from soldier_deap.engine import jit
from soldier_deap.engine import play as fast
from soldier_deap.programs import sets
from soldier_deap.records import Outcomes
from soldier_deap.rules import DEFAULT_RULES, Rules
from soldier_deap.scores import Tally
from tests.engine.test_agreement import (
    EXAMPLE,
    STACK_TREES,
    TYPED_TREES,
    assert_same,
    parse,
    random_trees,
    size,
)

ARENA_NAME = "paper"


@pytest.fixture(scope="module")
def arena():
    return get_arena(ARENA_NAME)


@pytest.fixture(scope="module")
def stack():
    return sets.get_pset("stack")


def test_chunks_give_one_big_chunk(arena, stack):
    tree = parse(STACK_TREES[2], stack)
    battles = size(3000, 40)
    whole, whole_counts = fast.play(tree, arena, seed=3, battles=battles, hit_counts=True)
    for chunk in (1, 7, battles // 3 + 1):
        if chunk == 1 and battles > 100:
            continue  # one battle a call is slow only for the overhead; 7 covers ragged ends
        parts, counts = fast.play(
            tree, arena, seed=3, battles=battles, hit_counts=True, chunk=chunk
        )
        assert_same(whole, parts, f"chunk {chunk}")
        np.testing.assert_array_equal(whole_counts, counts)
    assert whole.battle.tolist() == list(range(battles))


def test_any_split_of_indices(arena, stack):
    tree = parse(STACK_TREES[0], stack)
    battles = size(2000, 40)
    whole = fast.play(tree, arena, seed=11, battles=battles, first_battle=500)
    rng = random.Random(1)
    for _ in range(3):
        cuts = sorted(rng.sample(range(1, battles), 4))
        bounds = [0, *cuts, battles]
        parts = [
            fast.play(tree, arena, seed=11, battles=b - a, first_battle=500 + a)
            for a, b in zip(bounds, bounds[1:], strict=False)
        ]
        assert_same(whole, Outcomes.concatenate(parts), f"split at {cuts}")
    # and in any order: a battle depends only on (seed, index)
    backwards = [fast.play(tree, arena, seed=11, battles=1, first_battle=500 + i) for i in (5, 2)]
    assert_same(whole[[5, 2]], Outcomes.concatenate(backwards), "single battles")


def test_threads_do_not_change_results(arena, stack):
    tree = parse(STACK_TREES[1], stack)
    battles = size(4000, 30)
    with jit.threads(1):
        one = fast.play(tree, arena, seed=2, battles=battles)
    with jit.threads(2):
        two = fast.play(tree, arena, seed=2, battles=battles)
    assert_same(one, two, "1 vs 2 threads")


def _behaviours(arena):
    """Single trees of every set, behaviour lines and multi-gene individuals with selectors."""
    stack = sets.get_pset("stack")
    behaviours = random_trees(stack, size(40, 6), seed=7) + [parse(s, stack) for s in STACK_TREES]
    behaviours.append(EXAMPLE)  # a behaviour line, parsed with the stack set
    selectors = [None] * len(behaviours)
    genes = random_trees(stack, 5, seed=8)
    behaviours += [genes, genes[:4], genes[:2]]
    selectors += [
        contexts.StageSelector(),
        contexts.RoomSelector.for_arena(arena),
        contexts.NearestPoint(
            "generic",
            np.linspace(0.0, 1.0, 40).reshape(2, 20),
            contexts.space_scales("generic", DEFAULT_RULES),
        ),
    ]
    return behaviours, selectors


def test_play_many_equals_play_one_by_one(arena):
    behaviours, selectors = _behaviours(arena)
    battles = size(120, 10)
    many = fast.play_many(behaviours, arena, DEFAULT_RULES, 5, battles, selectors=selectors)
    assert len(many) == len(behaviours)
    for k, (behaviour, selector) in enumerate(zip(behaviours, selectors, strict=True)):
        one = fast.play(behaviour, arena, seed=5, battles=battles, selector=selector)
        assert_same(one, many[k], f"behaviour {k}")


def test_play_many_typed_and_odd_rules(arena):
    rules = Rules(steps=40, stack_size=4, hit_slope=0.06)
    typed = sets.make_pset("typed", rules)
    behaviours = [parse(line, typed) for line in TYPED_TREES] + random_trees(typed, 6, seed=3)
    battles = size(80, 8)
    many = fast.play_many(behaviours, arena, rules, 9, battles, first_battle=77)
    for k, tree in enumerate(behaviours):
        assert_same(fast.play(tree, arena, rules, 9, battles, first_battle=77), many[k], f"{k}")
        assert many[k].battle.tolist() == list(range(77, 77 + battles))
    assert fast.play_many([], arena, rules, 9, battles) == []


def test_tally_equals_tally_of_outcomes(arena, stack):
    rules = Rules(steps=60)
    tree = parse(STACK_TREES[3], stack)
    battles = size(5000, 40)
    outcomes = fast.play(tree, arena, rules, seed=4, battles=battles, first_battle=9)
    done = []
    total = fast.tally(
        tree, arena, rules, seed=4, battles=battles, first_battle=9, chunk=battles // 4 + 1,
        progress=done.append,
    )  # fmt: skip
    assert total == Tally.from_outcomes(outcomes, rules)
    assert sum(done) == battles and len(done) == 4
    assert total.n == battles and total.found > 0


def test_tally_memory_stays_flat(arena, stack):
    tree = parse(EXAMPLE, stack)
    battles, chunk = size(200_000, 400), size(10_000, 100)
    fast.tally(tree, arena, battles=chunk, chunk=chunk)  # warm up: compile, tables
    tracemalloc.start()
    try:
        fast.tally(tree, arena, battles=battles, chunk=chunk)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    # about one chunk of per-battle arrays at a time, not all the battles' 16 bytes each
    assert peak < 40 * chunk + 2_000_000, peak


def test_zero_battles_and_progress(arena, stack):
    tree = parse(EXAMPLE, stack)
    assert len(fast.play(tree, arena, battles=0)) == 0
    assert fast.tally(tree, arena, battles=0) == Tally.empty()
    done = []
    fast.play(tree, arena, battles=25, chunk=10, progress=done.append)
    assert done == [10, 10, 5]


def test_hit_counts_of_genes(arena):
    stack = sets.get_pset("stack")
    genes = [parse(line, stack) for line in STACK_TREES]
    selector = contexts.RoomSelector.for_arena(arena)
    outcomes, counts = fast.play(
        genes, arena, seed=1, battles=size(200, 20), selector=selector, hit_counts=True
    )
    assert [len(c) for c in counts] == [len(g) for g in genes]
    assert sum(int(c[0]) for c in counts) == int(outcomes.steps.sum())  # one gene runs a step


def test_validation(arena, stack):
    tree = parse(EXAMPLE, stack)
    for bad in ({"battles": -1}, {"seed": -3}, {"first_battle": -1}, {"chunk": 0}):
        with pytest.raises(ValueError):
            fast.play(tree, arena, **{"battles": 5, **bad})
    with pytest.raises(ValueError, match="selector"):
        fast.play([tree, tree], arena, battles=5)
    with pytest.raises(ValueError, match="genes"):
        fast.play([tree, tree], arena, battles=5, selector=contexts.StageSelector())
    with pytest.raises(ValueError, match="selector points"):
        fast.play(
            [tree, tree], arena, battles=5,
            selector=contexts.NearestPoint("xy", np.zeros((3, 2)), np.ones(2)),
        )  # fmt: skip
    with pytest.raises(ValueError, match="selectors"):
        fast.play_many([tree, tree], arena, battles=5, selectors=[None])
    with pytest.raises(TypeError):
        fast.play([tree, 3], arena, battles=5)
