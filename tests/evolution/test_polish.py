"""Polishing (evolution.polish): the race on common battles, and the run option."""

import argparse
import json
from dataclasses import replace

import pytest

from soldier_deap import scores
from soldier_deap.arena import get_arena
from soldier_deap.evolution import polish
from soldier_deap.evolution.algorithms import eaSoldier, new_state
from soldier_deap.evolution.checkpoint import load_checkpoint, save_checkpoint
from soldier_deap.evolution.evaluate import tallies_of
from soldier_deap.evolution.options import add_run_arguments, resolve_preset, run_config, run_meta
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.programs.files import load_behaviour
from soldier_deap.programs.parse import parse_program
from soldier_deap.rules import DEFAULT_RULES
from tests.scripts import load_experiment


def tree_pset():
    return load_behaviour("turn_and_shoot").pset()


def _toolbox(set_name="typed", **options):
    return make_toolbox(GPConfig(set_name=set_name, battles=12, **options), get_arena(), seed=4)


def test_race_stages_grow_tenfold_and_refuse_nothing_to_play():
    assert polish.race_stages(3) == ((3, 300), (30, 30), (300, 1))
    assert polish.RACE == polish.race_stages(200)
    with pytest.raises(ValueError, match="polish battles must be >= 1, got 0"):
        polish.race_stages(0)
    with pytest.raises(ValueError, match="GPConfig.polish must be >= 0"):
        GPConfig(polish=-1)
    arenas = [get_arena(name) for name in ("paper", "bunker", "corridors")]
    spec = make_toolbox(GPConfig(battles=12), arenas).spec
    tree = load_behaviour("turn_and_shoot").tree
    with pytest.raises(ValueError, match="--polish-battles must be at least 3"):
        polish.polish(tree, None, spec, tree_pset(), 0, DEFAULT_RULES, stages=((2, 1),))


def test_the_race_keeps_a_better_program_and_only_a_better_one():
    toolbox = _toolbox()
    idle = parse_program("RETURN(NOTHING, 0.0, 0.0, 0.0, 0.0)", toolbox.pset)
    strong = load_behaviour("champion_typed").tree
    stages = ((30, 2), (300, 1))
    first = polish.POLISH_FIRST_BATTLE
    index, (before, after), (t0, t1) = polish.race(
        [idle, idle, strong], toolbox.spec, first, stages
    )
    assert index == 2 and after > before
    # the figures are the last stage's: 300 battles after the first stage's 30
    spec = toolbox.spec
    again = tallies_of([idle, strong], replace(spec, battles=300), 0, first + 30)
    assert (t0, t1) == tuple(again)
    assert before == scores.get_fitness(spec.fitness).values(again[0])
    # nothing better: no winner, and the program's own figures
    index, (before, after), (t0, t1) = polish.race(
        [strong, idle, idle], toolbox.spec, first, stages
    )
    assert index == 0 and after is None and t1 is None and t0.n == 300


def test_a_polish_does_not_depend_on_how_its_battles_are_spread():
    toolbox = _toolbox("stack")
    tree = parse_program(
        "RETURN(IF_I_CAN_SEE_IT(SHOOT, TURN_LEFT), MOVE_FORWARD, 0.0, 0.0, 0.0)", toolbox.pset
    )
    other = parse_program("RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0)", toolbox.pset)
    stages = ((6, 8), (24, 1))
    args = (tree, other, toolbox.spec, toolbox.pset, 3, DEFAULT_RULES)
    a = polish.polish(*args, stages=stages)
    b = polish.polish(*args, map, 5, stages)
    assert str(a[0]) == str(b[0]) and a[1] == replace(b[1], seconds=a[1].seconds)
    report = a[1]
    assert report.edits > 0 and report.parent in (0, 1)
    parent = [tree, other][report.parent]
    if report.leaf is not None:
        assert report.after > report.before and "->" in report.text()
    else:
        assert "none beat it" in report.text()
    if report.kept == "edit":
        assert report.guard in str(a[0]) and str(a[0]) != str(parent)
    else:
        assert str(a[0]) == str({"best": tree, "known": other}[report.kept])


def test_the_newest_best_is_polished_and_the_better_program_kept():
    toolbox = _toolbox()
    idle = parse_program("RETURN(NOTHING, 0.0, 0.0, 0.0, 0.0)", toolbox.pset)
    strong = load_behaviour("champion_typed").tree
    stages = ((2, 1), (2, 1), (200, 1))
    args = (idle, strong, toolbox.spec, toolbox.pset, 0, DEFAULT_RULES)
    # the population's best is polished, and the better of the result and the
    # last polish's program is kept
    tree, report = polish.polish(*args, stages=stages)
    assert report.parent == 0 and report.kept == "known" and str(tree) == str(strong)
    assert "the last polish's program stays" in report.text()
    # a program whose edits lost a race is not polished again: the other is
    tree, other = polish.polish(*args, stages=stages, settled=[str(idle)])
    assert other.parent == 1 and "the last polish's program raced" in other.text()
    tree, none = polish.polish(*args, stages=stages, settled=[str(strong), str(idle)])
    assert none.parent is None and none.edits == 0 and str(tree) == str(strong)
    assert "no polish" in none.text()


def test_runs_with_polish_log_each_polish_keep_its_program_and_repeat_exactly(tmp_path):
    def toolbox():
        return _toolbox("stack", polish=2, polish_battles=2, init_max=2)

    def run(generations):
        return eaSoldier(new_state(toolbox(), 16, 4), toolbox(), generations)

    a, b = run(4), run(4)
    assert [str(i) for i in a.population] == [str(i) for i in b.population]
    lines = [entry.get("polish") for entry in a.logbook]
    assert [line is not None for line in lines] == [False, True, False, True]
    assert "edits of the population's best raced" in lines[1]
    # the polish's program is the first of every later population
    assert str(a.population[0]) == a.extra["polished"]
    assert not a.population[0].fitness.valid
    # a stop after the first polish and a resume end the same
    half = run(2)
    assert "polished" in half.extra
    path = tmp_path / "checkpoint.json"
    save_checkpoint(path, half, {})
    tb = toolbox()
    state, _ = load_checkpoint(path, tb)
    resumed = eaSoldier(state, tb, 4)
    assert [str(i) for i in resumed.population] == [str(i) for i in a.population]
    assert resumed.extra == a.extra


def test_the_polish_options_reach_the_run_and_its_checkpoint():
    parser = add_run_arguments(argparse.ArgumentParser())
    args = resolve_preset(parser.parse_args(["--polish", "50", "--polish-battles", "40"]))
    config = run_config(args)
    assert (config.polish, config.polish_battles) == (50, 40)
    meta = run_meta(args, config)
    assert (meta["polish"], meta["polish_battles"]) == (50, 40)
    assert resolve_preset(parser.parse_args(["--preset", "paper"])).polish == 0


def test_the_polish_script_races_saves_and_reports(tmp_path, capsys):
    script = load_experiment("polish")
    out, figures = tmp_path / "winner.txt", tmp_path / "figures.json"
    argv = ["turn_and_shoot", "--battles", "1", "--test-battles", "200"]
    assert script.main([*argv, "--out", str(out), "--json", str(figures)]) == 0
    printed = capsys.readouterr().out
    assert "edits of the population's best raced" in printed
    assert "program on 200 test battles" in printed and "winner on 200" in printed
    winner = load_behaviour(str(out))
    assert winner.set_name == "stack" and "polished:" in winner.comments[0]
    data = json.loads(figures.read_text())
    assert data["program"]["n"] == 200 and data["polish"] in printed
