from tests.scripts import load_experiment


def test_the_worked_example_runs_with_deaps_own_algorithm(capsys):
    module = load_experiment("custom_script")
    logbook, hof = module.main(["--population", "20", "--generations", "2", "--seed", "3"])
    assert [entry["gen"] for entry in logbook] == [0, 1, 2]
    assert len(hof) == 5 and all(ind.fitness.valid for ind in hof)
    assert hof[0].fitness.values[0] >= max(entry["max"] for entry in logbook) - 1e-9
    assert "Successful test" in capsys.readouterr().out


def test_the_evaluators_map_gives_each_generation_new_battles():
    from soldier_deap.arena import get_arena
    from soldier_deap.evolution.algorithms import new_state
    from soldier_deap.evolution.evaluate import Evaluator, tallies_of
    from soldier_deap.evolution.toolbox import GPConfig, make_toolbox

    toolbox = make_toolbox(GPConfig(battles=10, fitness="points"), get_arena(), seed=2)
    population = new_state(toolbox, 8, 2).population
    evaluator = Evaluator(toolbox.spec)
    first = evaluator.map(evaluator, population)
    second = evaluator.map(evaluator, population)
    assert evaluator.generation == 2
    for g, values in ((0, first), (1, second)):
        expected = tallies_of(population, toolbox.spec, g)
        assert values == [(t.points_twentieths / (20 * t.n),) for t in expected]
        # one by one, at the same generation, gives the same values
        evaluator.generation = g
        assert [evaluator(ind) for ind in population] == values
    assert first != second  # new battles
    assert evaluator.map(len, [[1, 2], [3]]) == [2, 1]  # any other function is mapped plainly
