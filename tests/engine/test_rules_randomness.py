"""The reference engine against RULES.md section 11, Randomness: the stream of a battle.

Each test is named for the rule it checks.
"""

from soldier_deap.engine.reference import play_reference
from soldier_deap.programs.parse import parse_program
from soldier_deap.programs.sets import get_pset

from .situations import (
    paper,
)

# == Section 11: the stream of a battle =======================================


def test_a_battle_replays_exactly_and_battles_split_any_way():
    arena = paper()
    pset = get_pset("stack")
    line = "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(1, TURN_LEFT, MOVE_FORWARD)), 0.0, 0.0, 0.0, 0.0)"
    tree = parse_program(line, pset)
    first = play_reference(tree, pset, arena, seed=9, battles=12, trajectory=True)
    again = play_reference(tree, pset, arena, seed=9, battles=range(6, 12), trajectory=True)
    assert [r.battle for r in first] == list(range(12))
    assert first[6:] == again
    assert play_reference(tree, pset, arena, seed=9, battles=12, trajectory=True) == first
    assert play_reference(tree, pset, arena, seed=10, battles=12, trajectory=True) != first
