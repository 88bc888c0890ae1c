"""Introns from hit counts, and simplified programs that play the same battles identically."""

import random

import numpy as np
import pytest
from deap import gp

from soldier_deap.arena import get_arena
from soldier_deap.engine import jit
from soldier_deap.engine.play import play
from soldier_deap.programs import sets
from soldier_deap.programs.files import example_names, load_behaviour, parse_behaviour
from soldier_deap.programs.parse import parse_program
from soldier_deap.review.introns import (
    find_introns,
    intron_report,
    intron_stats,
    simplest_node,
    simplify,
)
from soldier_deap.review.listing import is_parameter

BATTLES = 60 if jit.DISABLED else 3000
SEED, FIRST = 4, 100

# Each holds branches that can never run (x and y are at most 19), an ADF body
# never called, and branches that run only in some battles.
DEAD = {
    "stack": (
        "RETURN(IFXGT(20, DO_TWO(0, TURN_LEFT, PUSH_TARGET_POSITION(3, 4)), IF_I_CAN_SEE_IT(SHOOT,"
        " DO_TWO(0, ADF1, MOVE_FORWARD))), TURN_RIGHT, ADD(MY_X_POS, 3.0), 0.0, 0.0)",
        "RETURN(IFXGT(20, 0.0, IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, ADF1, MOVE_FORWARD))),"
        " TURN_RIGHT, 0.0, 0.0, 0.0)",
    ),
    "plain": (
        "RETURN(IFGTZ(SUBTRACT(MY_Y_POS, 20.0), STORE_IN_REGISTER(5, TURN_AROUND),"
        " IF_I_CAN_SEE_IT(SHOOT, IFGTZ(TURN_LEFT, SHOOT, MOVE_FORWARD))), 0.0, 0.0,"
        " SUBTRACT(MY_X_POS, 2.0), 0.0)",
        "RETURN(IFGTZ(SUBTRACT(MY_Y_POS, 20.0), 0.0, IF_I_CAN_SEE_IT(SHOOT, IFGTZ(TURN_LEFT,"
        " SHOOT, MOVE_FORWARD))), 0.0, 0.0, 0.0, 0.0)",
    ),
    "typed": (
        "RETURN(IF(AND(X_GT(20), I_CAN_SEE_IT), MOVE_TO(ENEMY_POSITION), IF(I_CAN_SEE_IT, SHOOT,"
        " IFGTZ(IF_NUMBER(Y_GT(20), STORE_IN_REGISTER(3, TURN_LEFT), TURN_RIGHT), SHOOT,"
        " MOVE_FORWARD))), 0.0, ADD(1.0, 2.0), 0.0, 0.0)",
        "RETURN(IF(AND(X_GT(20), I_AM_HURT), NOTHING, IF(I_CAN_SEE_IT, SHOOT,"
        " IFGTZ(IF_NUMBER(Y_GT(20), 0.0, TURN_RIGHT), SHOOT, MOVE_FORWARD))), 0.0, 0.0, 0.0, 0.0)",
    ),
}


@pytest.fixture(scope="module")
def arena():
    return get_arena("paper")


def batch(tree, arena, selector=None):
    return play(tree, arena, seed=SEED, battles=BATTLES, first_battle=FIRST, selector=selector,
                hit_counts=True)  # fmt: skip


def kept_indices(tree, counts):
    """Old index -> new index of the nodes :func:`simplify` keeps, in order."""
    kept, new, i = {}, 0, 0
    while i < len(tree):
        if i and counts[i] == 0 and not is_parameter(tree[i]):
            i, new = tree.searchSubtree(i).stop, new + 1
        else:
            kept[i], i, new = new, i + 1, new + 1
    return kept


def assert_same_play(tree, pset, arena, selector=None):
    """Simplify on a batch's counts; the result plays the batch identically. Return sizes."""
    single = isinstance(tree, gp.PrimitiveTree)
    trees = [tree] if single else tree
    outcomes, counts = batch(tree, arena, selector)
    counts = [counts] if single else counts
    simple = [simplify(t, pset, c) for t, c in zip(trees, counts, strict=True)]
    again, new_counts = batch(simple[0] if single else simple, arena, selector)
    new_counts = [new_counts] if single else new_counts
    assert outcomes.equal_battles(again) == []
    for old, new, c, nc in zip(trees, simple, counts, new_counts, strict=True):
        assert str(parse_program(str(new), pset)) == str(new)  # a valid program line
        for i, j in kept_indices(old, c).items():  # the kept nodes ran exactly as often
            assert nc[j] == c[i]
        replaced = [j for j in range(len(new)) if j not in kept_indices(old, c).values()]
        assert all(nc[j] == 0 for j in replaced)
    return sum(map(len, trees)), sum(map(len, simple))


@pytest.mark.parametrize("set_name", sorted(DEAD))
def test_dead_branches_are_found_and_replaced(set_name, arena):
    pset = sets.get_pset(set_name)
    line, expected = DEAD[set_name]
    tree = parse_program(line, pset)
    _, counts = batch(tree, arena)
    introns = find_introns(tree, counts)
    assert [i.index for i in introns] == [
        i for i in range(1, len(tree)) if counts[i] == 0 and not is_parameter(tree[i])
    ]
    assert {i.body for i in introns} >= {"main", "ADF2" if set_name != "plain" else "ADF3"}
    top = introns[0]
    assert top.root == top.index and top.body == "main"
    assert all(tree.searchSubtree(i.root).start <= i.index < tree.searchSubtree(i.root).stop
               for i in introns)  # fmt: skip
    simple = simplify(tree, pset, counts)
    assert str(simple) == expected
    before, after = assert_same_play(tree, pset, arena)
    assert after < before
    stats = intron_stats(tree, pset, counts)
    assert stats["nodes"] == len(tree) and stats["simplified_nodes"] == len(simple)
    assert stats["simplified_nodes"] == len(tree) - stats["intron_nodes"] + stats["subtrees"]
    report = intron_report(tree, pset, counts)
    assert f"simplified: {len(tree)} -> {len(simple)} nodes" in report
    assert all(f"{i.index:>6} {i.depth:>5}  {i.body:<5}" in report for i in introns)


@pytest.mark.parametrize("name", example_names())
def test_examples_play_identically_simplified(name, arena):
    behaviour = load_behaviour(name)
    before, after = assert_same_play(behaviour.tree, behaviour.pset(), arena)
    assert after <= before


@pytest.mark.parametrize("set_name", ["plain", "stack", "typed"])
def test_random_trees_play_identically_simplified(set_name, arena):
    pset = sets.get_pset(set_name)
    rng = random.Random(17)
    sizes = []
    for k in range(10):
        tree = sets.gen_program(pset, 2, 3 + k % 5, rng=rng, kind=("grow", "full")[k % 2])
        sizes.append(assert_same_play(tree, pset, arena))
    assert sum(a for _, a in sizes) < sum(b for b, _ in sizes)


def test_genes_simplified_one_by_one_play_identically(arena):
    text = "# set: stack\n# context: rooms\n" + "".join(
        f"gene {room}: RETURN(IFXGT({5 + 3 * i}, DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT,"
        f" MOVE_FORWARD)), IFYGT(20, SHOOT, MOVE_TO_IWG)), 0.0, 0.0, 0.0, 0.0)\n"
        for i, room in enumerate("ABCD")
    )
    behaviour = parse_behaviour(text)
    trees, selector = behaviour.for_arena(arena)
    before, after = assert_same_play(list(trees), behaviour.pset(), arena, selector)
    assert after < before


def test_parameters_are_never_replaced_on_their_own():
    pset = sets.get_pset("stack")
    tree = parse_program("RETURN(DO_TWO(1, SHOOT, MOVE_LEFT), 0.0, 0.0, 0.0, 0.0)", pset)
    counts = np.array([5, 5, 0, 3, 2, 0, 0, 0, 0])  # the mode parameter's count says 0
    assert str(simplify(tree, pset, counts)) == str(tree)
    assert [i.index for i in find_introns(tree, counts)] == [5, 6, 7, 8]
    with pytest.raises(ValueError, match="hit counts"):
        simplify(tree, pset, counts[:-1])


def test_simplest_nodes_have_the_slot_type():
    pset = sets.get_pset("typed")
    assert simplest_node(pset, sets.Number).value == 0.0
    for type_, name in ((sets.Action, "NOTHING"), (sets.Bool, "I_AM_HURT"),
                        (sets.Cell, "MY_POSITION")):  # fmt: skip
        node = simplest_node(pset, type_)
        assert node.name == name and node.ret is type_
    with pytest.raises(ValueError, match="no side-effect-free"):
        simplest_node(pset, sets.Mode)
