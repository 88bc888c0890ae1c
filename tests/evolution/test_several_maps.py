"""Training on several maps: the battles of an evaluation spread evenly over them."""

import pytest

from soldier_deap.arena import get_arena
from soldier_deap.engine.play import tally
from soldier_deap.evolution.algorithms import new_state
from soldier_deap.evolution.evaluate import EvalSpec, map_shares, tallies_of
from soldier_deap.evolution.options import map_names
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.rules import DEFAULT_RULES


def test_map_shares_are_contiguous_and_near_equal():
    assert map_shares(10, 3) == [(0, 4), (4, 3), (7, 3)]
    assert map_shares(120, 1) == [(0, 120)]
    assert sum(c for _, c in map_shares(121, 4)) == 121


def test_an_evaluation_on_three_maps_is_the_sum_of_its_blocks():
    arenas = [get_arena(name) for name in ("paper", "bunker", "corridors")]
    toolbox = make_toolbox(GPConfig(battles=10), arenas, seed=3)
    population = new_state(toolbox, 6, 3).population
    got = tallies_of(population, toolbox.spec, 2)
    first = toolbox.spec.first_battle(2)
    for ind, t in zip(population, got, strict=True):
        parts = [
            tally([ind], arena, DEFAULT_RULES, 3, count, pset=toolbox.pset,
                  first_battle=first + offset)
            for arena, (offset, count) in zip(arenas, map_shares(10, 3), strict=True)
        ]  # fmt: skip
        assert t == parts[0] + parts[1] + parts[2]
        assert t.n == 10


def test_several_maps_need_enough_battles_and_distinct_names():
    arenas = [get_arena("paper"), get_arena("bunker")]
    with pytest.raises(ValueError, match=r"battles per evaluation \(1\) must be at least"):
        EvalSpec.make("stack", "staged", arenas, DEFAULT_RULES, 0, 1)
    assert map_names("paper, bunker") == ["paper", "bunker"]
    with pytest.raises(ValueError, match="an empty map name"):
        map_names("paper,")
    with pytest.raises(ValueError, match="a map named twice"):
        map_names("paper,paper")
