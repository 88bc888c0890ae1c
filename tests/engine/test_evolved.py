"""Evolved programs: the fast engine, with its batch lowering and its merging of programs
that play alike, agrees with the reference engine on the population of a short real run."""

import functools

import numpy as np
import pytest

from soldier_deap import contexts
from soldier_deap.arena import get_arena
from soldier_deap.engine import batch as B
from soldier_deap.engine import pack as P
from soldier_deap.engine import play as fast
from soldier_deap.evolution.algorithms import eaSoldier, new_state
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.programs import sets
from soldier_deap.rules import DEFAULT_RULES
from tests.engine.test_agreement import assert_same, parse, reference, size


@functools.cache
def evolved(set_name):
    """The population after a few generations of a short seeded run of set ``set_name``."""
    toolbox = make_toolbox(GPConfig(set_name=set_name, battles=size(20, 6)), get_arena(), seed=3)
    state = new_state(toolbox, size(60, 16), 3)
    eaSoldier(state, toolbox, size(6, 2))
    return toolbox.pset, state.population


@pytest.mark.parametrize("set_name", ["stack", "typed", "typed-sneak", "typed-stealth"])
def test_evolved_programs_agree_with_the_reference_engine(set_name):
    pset, population = evolved(set_name)
    arena = get_arena()
    battles, first = size(12, 4), 7_000
    got = fast.play_many(population, arena, DEFAULT_RULES, 5, battles, first_battle=first)
    for k, (tree, outcomes) in enumerate(zip(population, got, strict=True)):
        expected = reference(tree, pset, arena, DEFAULT_RULES, 5, battles, first)
        assert_same(expected, outcomes, f"{set_name} evolved {k}: {tree}")


def test_programs_that_play_alike_are_played_once_with_the_same_results():
    pset = sets.get_pset("stack")
    lines = [
        "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, TURN_LEFT, MOVE_FORWARD)), 0.0, 0.0, 0.0, 0.0)",
        # the same but for an ADF body nothing calls, and what follows an action
        "RETURN(IF_I_CAN_SEE_IT(DO_TWO(0, SHOOT, MOVE_LEFT), DO_TWO(0, TURN_LEFT, MOVE_FORWARD)),"
        " 0.0, 0.0, ADD(1.5, MY_X_POS), 0.0)",
        # a different constant that a run reads
        "RETURN(IFGTZ(SUBTRACT(MY_X_POS, 3.5), SHOOT, MOVE_FORWARD), 0.0, 0.0, 0.0, 0.0)",
        "RETURN(IFGTZ(SUBTRACT(MY_X_POS, 4.5), SHOOT, MOVE_FORWARD), 0.0, 0.0, 0.0, 0.0)",
        # an ADF that is called: its body matters
        "RETURN(IFGTZ(ADF2, SHOOT, MOVE_FORWARD), 0.0, 1.0, 0.0, 0.0)",
        "RETURN(IFGTZ(ADF2, SHOOT, MOVE_FORWARD), 0.0, -1.0, 0.0, 0.0)",
    ]
    trees = [parse(line, pset) for line in lines]
    trees = trees + trees[::-1]
    arena = get_arena()
    packed = fast.prepare(trees, arena)
    who, inverse = P.distinct(packed)
    assert who.tolist() == [0, 2, 3, 4, 5]
    assert inverse.tolist() == [0, 0, 1, 2, 3, 4, 4, 3, 2, 1, 0, 0]
    merged, _ = fast.run_pack(packed, arena, DEFAULT_RULES, 2, 0, size(80, 20))
    alone, _ = fast.run_pack(packed, arena, DEFAULT_RULES, 2, 0, size(80, 20), hit_counts=True)
    np.testing.assert_array_equal(merged, alone)  # counting plays every individual


def test_genes_of_contextual_individuals_are_never_merged():
    pset = sets.get_pset("stack")
    tree = parse("RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0)", pset)
    arena = get_arena()
    first = contexts.encode_first(arena)
    room = (contexts.SELECT_ROOM, 0, np.zeros((1, 1)), np.zeros(1), np.zeros(arena.n, np.int32))
    lowered = B.lower_many([tree, tree, tree])
    packed = P.pack([[lowered[0]], [lowered[1]], [lowered[2]]], [first, room, first])
    assert P.distinct(packed)[0].tolist() == [0, 1]


def test_equal_hashes_are_confirmed_row_by_row(monkeypatch):
    pset, population = evolved("stack")
    packed = fast.prepare(population, get_arena())
    honest = P.distinct(packed)
    keys = P._behaviour_keys

    def colliding(*args):
        keys(*args)
        args[-1][:] = 7  # every hash the same

    monkeypatch.setattr(P, "_behaviour_keys", colliding)
    forced = P.distinct(packed)
    np.testing.assert_array_equal(forced[0], honest[0])
    np.testing.assert_array_equal(forced[1], honest[1])


@pytest.mark.parametrize(
    "name",
    [
        "champion_sneaker",
        "champion_stack",
        "champion_stalker",
        "champion_stealth",
        "champion_three_maps",
        "champion_typed",
        "champion_walker",
    ],
)
@pytest.mark.parametrize("map_name", ["paper", "bunker", "corridors"])
def test_the_shipped_champions_agree_with_the_reference_engine(name, map_name):
    # programs of real runs (15 and 4 minutes), on every shipped map, test battles
    from soldier_deap.programs.files import load_behaviour
    from soldier_deap.rng import TEST_FIRST_BATTLE

    behaviour, arena = load_behaviour(name), get_arena(map_name)
    (tree,), _ = behaviour.for_arena(arena)
    battles = size(60, 8)
    got = fast.play(tree, arena, DEFAULT_RULES, 0, battles, pset=behaviour.pset(),
                    first_battle=TEST_FIRST_BATTLE)  # fmt: skip
    expected = reference(tree, behaviour.pset(), arena, DEFAULT_RULES, 0, battles,
                         TEST_FIRST_BATTLE)  # fmt: skip
    assert_same(expected, got, f"{name} on {map_name}")
