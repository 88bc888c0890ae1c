import importlib.util
import os

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_the_worked_example_runs_with_deaps_own_algorithm(capsys):
    path = os.path.join(ROOT, "experiments", "custom_script.py")
    spec = importlib.util.spec_from_file_location("custom_script", path)
    module = importlib.util.module_from_spec(spec)
    spec.loader.exec_module(module)
    logbook, hof = module.main(["--population", "20", "--generations", "2", "--seed", "3"])
    assert [entry["gen"] for entry in logbook] == [0, 1, 2]
    assert len(hof) == 5 and all(ind.fitness.valid for ind in hof)
    assert hof[0].fitness.values[0] >= max(entry["max"] for entry in logbook) - 1e-9
    assert "Successful test" in capsys.readouterr().out
