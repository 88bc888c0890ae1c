import json
import os
import subprocess
import sys

import pytest

from soldier_deap.arena import get_arena
from soldier_deap.engine.play import tally
from soldier_deap.evolution.algorithms import eaSoldier, new_state
from soldier_deap.evolution.checkpoint import (
    CheckpointError,
    load_checkpoint,
    read_checkpoint,
    save_checkpoint,
)
from soldier_deap.evolution.evaluate import chunked, evaluate_population
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.rng import TEST_FIRST_BATTLE
from soldier_deap.scores import staged_fitness

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def small_run(generations, seed=5, population=24, set_name="stack", state=None, toolbox=None):
    toolbox = toolbox or make_toolbox(
        GPConfig(set_name=set_name, battles=12), get_arena(), seed=seed
    )
    state = state or new_state(toolbox, population, seed)
    eaSoldier(state, toolbox, generations)
    return state, toolbox


def hof_lines(state):
    return [(str(ind), ind.fitness.values) for ind in state.hall_of_fame]


@pytest.mark.parametrize("set_name", ["plain", "stack", "typed"])
def test_a_seeded_run_is_reproducible(set_name):
    a, _ = small_run(3, set_name=set_name)
    b, _ = small_run(3, set_name=set_name)
    assert hof_lines(a) == hof_lines(b)
    assert [str(i) for i in a.population] == [str(i) for i in b.population]
    c, _ = small_run(3, seed=6, set_name=set_name)
    assert hof_lines(a) != hof_lines(c)


def test_print_logbook_is_narrow_and_the_records_keep_the_program(tmp_path):
    state, _ = small_run(2)
    lines = str(state.logbook).splitlines()
    assert len(lines) == 3 + 2 and max(map(len, lines)) < 200  # was over 1,000
    assert "success" in lines[2] and "program" not in str(state.logbook)
    best = state.logbook.chapters["best"]
    assert [entry["program"] for entry in best] and all(e["program"] for e in best)
    # a resumed run's logbook prints the same way
    save_checkpoint(tmp_path / "c.json", state, {})
    resumed, _ = load_checkpoint(tmp_path / "c.json", small_run(0)[1])
    assert str(resumed.logbook).splitlines()[:3] == lines[:3]


def test_stop_and_resume_ends_with_the_same_hall_of_fame(tmp_path):
    straight, _ = small_run(5)
    first, toolbox = small_run(2)
    path = tmp_path / "checkpoint.json"
    save_checkpoint(path, first, {"run": "test"})
    state, meta = load_checkpoint(path, toolbox)
    assert meta == {"run": "test"}
    resumed, _ = small_run(5, state=state, toolbox=toolbox)
    assert hof_lines(resumed) == hof_lines(straight)
    assert [str(i) for i in resumed.population] == [str(i) for i in straight.population]


def test_results_do_not_depend_on_chunking():
    toolbox = make_toolbox(GPConfig(battles=10), get_arena(), seed=2)
    state = new_state(toolbox, 30, 2)
    pop_a = [toolbox.clone(i) for i in state.population]
    pop_b = [toolbox.clone(i) for i in state.population]
    evaluate_population(pop_a, toolbox.spec, 3, map, chunks=1)
    evaluate_population(pop_b, toolbox.spec, 3, map, chunks=7)
    assert [i.fitness.values for i in pop_a] == [i.fitness.values for i in pop_b]
    assert [len(c) for c in chunked(list(range(30)), 7)] == [5, 5, 4, 4, 4, 4, 4]


def test_a_damaged_or_foreign_checkpoint_is_refused(tmp_path):
    state, toolbox = small_run(1)
    path = tmp_path / "c.json"
    save_checkpoint(path, state, {})
    good = path.read_text()
    path.write_text(good.replace('"generation": 1', '"generation": 7'))
    with pytest.raises(CheckpointError, match="damaged"):
        read_checkpoint(path)
    path.write_text(good[: len(good) // 2])
    with pytest.raises(CheckpointError, match="damaged JSON"):
        read_checkpoint(path)
    path.write_text(json.dumps({"population": []}))
    with pytest.raises(CheckpointError, match="not a soldier-deap checkpoint"):
        read_checkpoint(path)
    with pytest.raises(CheckpointError, match="no such checkpoint"):
        read_checkpoint(tmp_path / "missing.json")
    # a checkpoint of a typed run does not load into a plain-set toolbox
    typed, typed_toolbox = small_run(1, set_name="typed")
    save_checkpoint(path, typed, {})
    plain_toolbox = make_toolbox(GPConfig(set_name="plain"), get_arena())
    with pytest.raises(CheckpointError, match="does not fit this run"):
        load_checkpoint(path, plain_toolbox)


def test_checkpoints_are_written_atomically(tmp_path, monkeypatch):
    state, _ = small_run(1)
    path = tmp_path / "c.json"
    save_checkpoint(path, state, {"n": 1})
    before = path.read_text()

    def fail(*args):
        raise OSError("disk full")

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError):
        save_checkpoint(path, state, {"n": 2})
    assert path.read_text() == before


def test_negative_or_tiny_population_is_refused():
    toolbox = make_toolbox(GPConfig(), get_arena())
    with pytest.raises(ValueError, match="population size must be >= 2, got -3"):
        new_state(toolbox, -3, 0)


def test_evolution_makes_visible_progress():
    arena = get_arena()
    toolbox = make_toolbox(GPConfig(set_name="stack", battles=40), arena, seed=11)
    state = new_state(toolbox, 150, 11)
    initial = [toolbox.clone(i) for i in state.population]
    evaluate_population(initial, toolbox.spec, 0)
    initial_best = max(initial, key=lambda i: i.fitness)
    eaSoldier(state, toolbox, 8)

    def held_out(ind):
        t = tally([ind], arena, seed=99, battles=3000, pset=toolbox.pset,
                  first_battle=TEST_FIRST_BATTLE)  # fmt: skip
        return staged_fitness(t)

    assert held_out(state.hall_of_fame[0]) > held_out(initial_best)


def run_script(args, tmp_path, *prefix):
    env = dict(os.environ, PYTHONPATH=ROOT)
    cmd = [sys.executable, *prefix, os.path.join(ROOT, "experiments", args[0]), *args[1:]]
    return subprocess.run(cmd, cwd=tmp_path, env=env, capture_output=True, text=True, timeout=600)


TINY = ["--population", "12", "--generations", "2", "--battles", "8", "--seed", "3"]


def test_scoop_and_plain_runs_give_the_same_hall_of_fame(tmp_path):
    plain = run_script(["stack_gp.py", *TINY, "--out", "a", "--test-battles", "2000"], tmp_path)
    assert plain.returncode == 0, plain.stderr
    scooped = run_script(
        ["stack_gp.py", *TINY, "--out", "b", "--test-battles", "0"],
        tmp_path,
        "-m",
        "scoop",
        "-n",
        "2",
    )
    assert scooped.returncode == 0, scooped.stderr + scooped.stdout
    a = read_checkpoint(tmp_path / "a" / "checkpoint.json")
    b = read_checkpoint(tmp_path / "b" / "checkpoint.json")
    assert a["hall_of_fame"] == b["hall_of_fame"]
    assert "gen    1" in plain.stdout
    assert (tmp_path / "a" / "best.txt").exists() and (tmp_path / "a" / "progress.png").exists()
    result = json.loads((tmp_path / "a" / "test.json").read_text())
    assert result["test"]["n"] == 2000
    # the strong preset's champion: by success, among the hall of fame and the last
    # population; the same one with SCOOP, and best.txt says how it was chosen
    assert (result["validation"]["by"], result["validation"]["pool"]) == ("success", "population")
    best = (tmp_path / "a" / "best.txt").read_text()
    assert "by success on 20000 validation battles" in best
    assert (tmp_path / "b" / "best.txt").read_text() == best


@pytest.mark.parametrize("script", ["base_gp.py", "typed_gp.py"])
def test_experiment_scripts_run_on_a_tiny_budget(script, tmp_path):
    done = run_script([script, *TINY, "--out", "out", "--test-battles", "500"], tmp_path)
    assert done.returncode == 0, done.stderr
    assert "Successful test" in done.stdout


def test_resume_refuses_a_checkpoint_of_another_run(tmp_path):
    first = run_script(["stack_gp.py", *TINY, "--out", "a", "--test-battles", "0"], tmp_path)
    assert first.returncode == 0, first.stderr
    # the set given again, and not the run's: refused, naming the checkpoint
    other = run_script(
        ["typed_gp.py", *TINY, "--set", "typed", "--out", "c", "--resume", "a/checkpoint.json"],
        tmp_path,
    )
    assert other.returncode == 2
    assert "a/checkpoint.json" in other.stderr and not (tmp_path / "c").exists()
    # not given: the script's default yields to the run's own set, which a line names
    same = run_script(["typed_gp.py", *TINY, "--resume", "a/checkpoint.json"], tmp_path)
    assert same.returncode == 0, same.stderr
    assert "resuming with the run's own " in same.stdout and ", set stack" in same.stdout


def test_ctrl_c_keeps_the_last_checkpoint_and_the_run_resumes(tmp_path):
    import signal
    import time

    # more generations than any machine runs before the signal, however loaded it is
    args = ["stack_gp.py", "--population", "60", "--generations", "100000", "--battles", "20"]
    args += ["--seed", "4", "--out", "run", "--test-battles", "0"]
    env = dict(os.environ, PYTHONPATH=ROOT)
    script = [sys.executable, os.path.join(ROOT, "experiments", args[0]), *args[1:]]
    proc = subprocess.Popen(script, cwd=tmp_path, env=env, stdout=subprocess.PIPE, text=True)
    checkpoint = tmp_path / "run" / "checkpoint.json"
    for _ in range(3000):
        if checkpoint.exists() and read_checkpoint(checkpoint)["generation"] >= 3:
            break
        time.sleep(0.1)
    proc.send_signal(signal.SIGINT)
    out, _ = proc.communicate(timeout=120)
    assert proc.returncode == 130  # interrupted, as shells report SIGINT
    assert "interrupted" in out
    stopped = read_checkpoint(checkpoint)
    assert 3 <= stopped["generation"] < 100000
    # the last progress line: "gen N of M", N the generations evaluated so far
    last_gen = int(out.strip().splitlines()[-2].split()[1])
    # every generation shown is in the checkpoint, and the checkpoint is whole
    assert stopped["generation"] >= last_gen
    assert stopped["logbook"][-1]["gen"] == stopped["generation"] - 1
    resumed = run_script(
        [*args[:4], str(stopped["generation"] + 2), *args[5:], "--resume", "run/checkpoint.json"],
        tmp_path,
    )
    assert resumed.returncode == 0, resumed.stderr
    assert read_checkpoint(checkpoint)["generation"] == stopped["generation"] + 2


def test_the_champion_is_the_best_candidate_on_validation_battles():
    from soldier_deap.evolution.champion import choose_champion
    from soldier_deap.programs.files import load_behaviour

    toolbox = make_toolbox(GPConfig(battles=10), get_arena(), seed=2)
    idle, scout = (toolbox.individual_from(load_behaviour(n).tree) for n in ("idle", "scout"))
    index, tallies = choose_champion([idle, scout, idle], toolbox.spec, 400)
    assert index == 1 and tallies[1].wins > tallies[0].wins == 0
    assert choose_champion([idle, idle], toolbox.spec, 50)[0] == 0  # ties: the first
    assert tallies[0].n == 400
