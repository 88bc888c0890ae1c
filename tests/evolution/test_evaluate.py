"""Evaluation: the fast paths (batch tallies, packed tasks) give what the plain path gives."""

import pickle

import numpy as np
import pytest

from soldier_deap import scores
from soldier_deap.arena import get_arena
from soldier_deap.engine.play import play_many
from soldier_deap.evolution.algorithms import new_state
from soldier_deap.evolution.evaluate import (
    EvalSpec,
    EvalTask,
    evaluate_population,
    evaluations_of,
    pack_of,
    run_task,
)
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.rules import DEFAULT_RULES


def serial_map(function, items):
    """A map that is not the built-in one: evaluation goes through tasks, as under SCOOP."""
    return [function(pickle.loads(pickle.dumps(item))) for item in items]


def plain_evaluations(population, arenas, spec, generation):
    """Tally.from_outcomes / battle_cases of play_many outcomes, map by map, joined."""
    from soldier_deap.evolution.evaluate import map_shares
    from soldier_deap.records import Outcomes

    first = spec.first_battle(generation)
    parts = [
        play_many(population, a, DEFAULT_RULES, spec.seed, count, first_battle=first + offset)
        for a, (offset, count) in zip(arenas, map_shares(spec.battles, len(arenas)), strict=True)
    ]
    joined = [Outcomes.concatenate([p[i] for p in parts]) for i in range(len(population))]
    levels = "staged" if spec.cases is True else spec.cases
    return [(scores.Tally.from_outcomes(o), scores.case_scores(o, levels)) for o in joined]


@pytest.mark.parametrize(
    "maps, levels",
    [
        (["paper"], True),
        (["paper", "bunker"], True),
        (["paper"], "survive"),
        (["paper", "bunker"], "approach"),
    ],  # fmt: skip
)
def test_fast_tallies_and_tasks_equal_outcome_by_outcome_scoring(maps, levels):
    arenas = [get_arena(name) for name in maps]
    toolbox = make_toolbox(GPConfig(battles=13), arenas[0], seed=4)
    population = new_state(toolbox, 25, 4).population
    spec = EvalSpec.make("stack", "staged", arenas, DEFAULT_RULES, 4, 13, cases=levels)
    expected = plain_evaluations(population, arenas, spec, 2)
    got = evaluations_of(population, spec, 2)
    assert [t for t, _ in got] == [t for t, _ in expected]
    for (_, a), (_, b) in zip(got, expected, strict=True):
        assert a.dtype == np.int8 and np.array_equal(a, b)
    in_process = [toolbox.clone(i) for i in population]
    by_tasks = [toolbox.clone(i) for i in population]
    evaluate_population(in_process, spec, 2)
    evaluate_population(by_tasks, spec, 2, serial_map, chunks=3)
    for a, b, (tally, cases) in zip(in_process, by_tasks, expected, strict=True):
        assert a.fitness.values == b.fitness.values == scores.get_fitness("staged").values(tally)
        assert a.tally == b.tally == tally
        assert np.array_equal(a.cases, cases) and np.array_equal(b.cases, cases)
        if cases is not None:  # never written into, so clones may share them
            assert not a.cases.flags.writeable and not b.cases.flags.writeable


def test_a_task_carries_packed_code_not_text():
    toolbox = make_toolbox(GPConfig(battles=7), get_arena(), seed=1)
    population = new_state(toolbox, 6, 1).population
    task = EvalTask(toolbox.spec, 0, (), pack_of(population, toolbox.spec))
    assert task.programs == () and task.packed.genes == ()
    results = run_task(pickle.loads(pickle.dumps(task)))
    for ind, (values, tally, cases) in zip(population, results, strict=True):
        (want,) = evaluations_of([ind], toolbox.spec, 0)
        assert tally == want[0].to_dict() and cases is None
        assert values == scores.get_fitness(toolbox.spec.fitness).values(want[0])


def test_tasks_play_each_behaviour_once_and_give_copies_its_result():
    # Copies and programs that differ only in unreachable code are sent once: the tasks
    # hold as many programs as pack.distinct finds, and every individual gets its result.
    from soldier_deap.engine.pack import distinct
    from soldier_deap.engine.play import prepare

    toolbox = make_toolbox(GPConfig(battles=9, selection="lexicase"), get_arena(), seed=2)
    population = new_state(toolbox, 8, 3).population
    population += [toolbox.clone(population[i]) for i in (0, 0, 3, 5)]
    spec = toolbox.spec
    sent = []

    def counting_map(function, tasks):
        sent.extend(len(task.packed.gene_start) - 1 for task in tasks)
        return serial_map(function, tasks)

    by_tasks = [toolbox.clone(i) for i in population]
    in_process = [toolbox.clone(i) for i in population]
    evaluate_population(by_tasks, spec, 4, counting_map, chunks=3)
    evaluate_population(in_process, spec, 4)
    packed = prepare(population, get_arena(), pset=toolbox.pset)
    assert sum(sent) == len(distinct(packed)[0]) <= len(population) - 4
    for a, b in zip(in_process, by_tasks, strict=True):
        assert a.fitness.values == b.fitness.values and a.tally == b.tally
        assert np.array_equal(a.cases, b.cases) and not b.cases.flags.writeable
