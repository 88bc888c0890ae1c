"""A run as a dataclass: RunSettings is the command line's settings, and runs the same."""

import dataclasses
import io

import pytest

import soldier_deap
from soldier_deap.arena import get_arena
from soldier_deap.evolution import folders, options
from soldier_deap.evolution import settings as settings_module
from soldier_deap.evolution.argv import settings_parser
from soldier_deap.evolution.checkpoint import (
    CheckpointError,
    load_checkpoint,
    read_checkpoint,
    save_checkpoint,
)
from soldier_deap.evolution.options import technique_parser
from soldier_deap.evolution.run import run
from soldier_deap.evolution.settings import DEFAULTS, RunSettings
from soldier_deap.evolution.techniques import TECHNIQUES, script_fitness
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox

TINY = dict(population=10, generations=2, battles=8, test_battles=0, validation_battles=0)


def test_the_settings_are_the_options_of_a_run_with_their_defaults():
    parsed = vars(technique_parser("cgp-rooms").parse_args([]))
    names = {f.name for f in dataclasses.fields(RunSettings)}
    assert set(parsed) - {"overwrite"} <= names
    defaults = RunSettings()
    for name, value in parsed.items():
        if name not in ("context", "evolve_contexts"):  # the technique's own
            assert getattr(defaults, name) == (tuple(value) if isinstance(value, list) else value)
    assert defaults.context is None  # plain GP unless told


@pytest.mark.parametrize("name", list(TECHNIQUES))
def test_every_script_parser_takes_its_defaults_from_the_settings(name):
    # one place for each default: RunSettings; a script sets only its set, fitness, contexts
    technique = TECHNIQUES[name]
    own = {"set_name": technique.set_name, "fitness": script_fitness(technique)}
    if technique.context is not None:
        own.update(context=technique.context, evolve_contexts=technique.evolve_contexts)
    parser = folders.add_folder_arguments(technique_parser(name))
    for action in parser._actions:
        if action.dest == "help":
            continue
        expected = own.get(action.dest, getattr(DEFAULTS, action.dest))
        assert action.default == expected, (name, action.dest)
    assert {a.dest for a in settings_parser()._actions} == {
        f.name for f in dataclasses.fields(RunSettings)
    }


def test_every_setting_has_a_type_and_a_default():
    for item in dataclasses.fields(RunSettings):
        assert item.type not in (object, "object") and item.default is not dataclasses.MISSING
    assert options.RunSettings is RunSettings and soldier_deap.RunSettings is RunSettings


def test_a_run_from_settings_is_the_run_from_the_command_line(tmp_path, capsys):
    run(RunSettings(**TINY, seed=3, out=str(tmp_path / "a"), quiet=True))
    argv = [f"--{k.replace('_', '-')}={v}" for k, v in TINY.items()]
    run(technique_parser("stack").parse_args([*argv, "--seed=3", f"--out={tmp_path / 'b'}"]))
    a, b = (read_checkpoint(tmp_path / x / "checkpoint.json") for x in "ab")
    assert a["hall_of_fame"] == b["hall_of_fame"] and a["meta"] == b["meta"]


@pytest.mark.parametrize(
    "field, value, message",
    [
        ("selection", "best", "RunSettings.selection: 'best' is not one of"),
        ("population", -3, "RunSettings.population: must be a positive integer, got -3"),
        ("checkpoint_share", 2.0, "RunSettings.checkpoint_share: must be a share in"),
    ],
)
def test_a_bad_setting_is_refused_naming_the_field(field, value, message):
    with pytest.raises(ValueError, match=message):
        RunSettings(**{field: value})


def test_a_run_leaves_its_settings_as_they_were(tmp_path):
    # run fills the preset's settings and a resume's budget into its own copy
    settings = RunSettings(**TINY, out=str(tmp_path / "a"), quiet=True, checkpoint_share=1.0)
    before = dataclasses.replace(settings)
    run(settings)
    assert settings == before and settings.population == 10 and settings.selection is None
    resumed = dataclasses.replace(
        settings, generations=3, resume=str(tmp_path / "a/checkpoint.json")
    )
    before = dataclasses.replace(resumed)
    run(resumed)
    assert resumed == before and resumed.minutes is None
    # parsed options: the same, and the namespace is not changed either
    args = technique_parser("stack").parse_args(["--population=10", "--generations=1",
                                                 "--battles=8", "--test-battles=0",
                                                 f"--out={tmp_path / 'b'}", "--quiet"])  # fmt: skip
    parsed = vars(args).copy()
    run(args)
    assert vars(args) == parsed


def test_a_run_returns_a_result_whose_dict_is_its_test_json(tmp_path):
    import json

    from soldier_deap.evolution.run import RunResult

    settings = RunSettings(**{**TINY, "test_battles": 100, "validation_battles": 20})
    result = run(dataclasses.replace(settings, out=str(tmp_path / "a"), quiet=True))
    assert isinstance(result, RunResult) and not result.interrupted
    assert result.to_dict() == json.loads((tmp_path / "a" / "test.json").read_text())
    assert list(result.to_dict()) == list(json.loads((tmp_path / "a" / "test.json").read_text()))
    assert result.test["n"] == 100 and result.validation["battles"] == 20
    # it reads as the dict runs returned before: test.json's keys and "interrupted"
    assert result["test"] == result.test and result.get("interrupted") is False
    assert "test" in result and "nothing" not in result and result.get("nothing") is None
    assert dict(result) == {**result.to_dict(), "interrupted": False}
    no_test = run(dataclasses.replace(settings, out=str(tmp_path / "b"), quiet=True,
                                      test_battles=0, validation_battles=0))  # fmt: skip
    assert no_test.test is None and "test" not in no_test and "validation" not in no_test


def test_a_resume_needs_only_the_checkpoint_and_continues_the_same_run(tmp_path):
    # the seed, population and search settings come from the checkpoint when not given
    given = dict(TINY, seed=3, population=12, selection="tournament", tournament=3, quiet=True)
    run(RunSettings(**{**given, "generations": 4}, out=str(tmp_path / "straight")))
    run(RunSettings(**given, out=str(tmp_path / "stopped")))
    checkpoint = str(tmp_path / "stopped" / "checkpoint.json")
    out = io.StringIO()
    run(RunSettings(resume=checkpoint, generations=4, test_battles=0, validation_battles=0), out)
    said = out.getvalue()
    assert f"{checkpoint}: resuming with the run's own seed 3, population 12, " in said
    assert ", selection tournament, " in said and ", tournament 3" in said
    a, b = (read_checkpoint(tmp_path / x / "checkpoint.json") for x in ("straight", "stopped"))
    assert b["generation"] == 4 and a["hall_of_fame"] == b["hall_of_fame"]
    assert a["meta"] == b["meta"]


def test_a_resume_takes_the_runs_set_and_map_when_left_at_the_scripts_default(tmp_path):
    # --set and --map have defaults (the script's), so a value of the class Unset says
    # "not given": a resume of a typed run on bunker needs neither option again
    given = dict(TINY, set_name="typed", map="bunker", quiet=True)
    run(RunSettings(**{**given, "generations": 3}, out=str(tmp_path / "straight")))
    run(RunSettings(**given, out=str(tmp_path / "stopped")))
    checkpoint = str(tmp_path / "stopped" / "checkpoint.json")
    out = io.StringIO()
    run(RunSettings(resume=checkpoint, generations=3), out)
    assert ", set typed, map bunker" in out.getvalue()
    a, b = (read_checkpoint(tmp_path / x / "checkpoint.json") for x in ("straight", "stopped"))
    assert a["hall_of_fame"] == b["hall_of_fame"] and a["meta"] == b["meta"]
    # given on the command line, a value is the user's: another set is still refused
    args = technique_parser("stack").parse_args(["--resume", checkpoint, "--generations=4"])
    assert isinstance(args.set_name, settings_module.Unset) and args.set_name == "stack"
    args = technique_parser("stack").parse_args(["--resume", checkpoint, "--set", "stack"])
    assert not isinstance(args.set_name, settings_module.Unset)
    with pytest.raises(CheckpointError, match=r"checkpoint.json: .*in the stack set$"):
        run(args)


def test_a_resume_refuses_a_setting_given_again_with_another_value(tmp_path):
    run(RunSettings(**TINY, seed=3, out=str(tmp_path / "a"), quiet=True))
    checkpoint = str(tmp_path / "a" / "checkpoint.json")
    with pytest.raises(CheckpointError, match=r"another run: \{'seed': \(3, 4\)\}"):
        run(RunSettings(**{**TINY, "generations": 3}, seed=4, resume=checkpoint, quiet=True))


def test_a_checkpoint_whose_settings_are_not_valid_is_refused_naming_it(tmp_path):
    run(RunSettings(**TINY, out=str(tmp_path / "a"), quiet=True))
    path = tmp_path / "a" / "checkpoint.json"
    data = read_checkpoint(path)
    own = GPConfig(set_name=data["meta"]["set"])  # the set the default ran (stack-stealth)
    state, _ = load_checkpoint(path, make_toolbox(own, get_arena()))
    save_checkpoint(path, state, {**data["meta"], "population": -3})  # a whole file, digest too
    with pytest.raises(CheckpointError, match=rf"^{path}: its settings are not valid .*got -3"):
        run(RunSettings(resume=str(path), generations=3, quiet=True))


def test_minutes_alone_lift_the_generation_limit(tmp_path, monkeypatch):
    # --generations left out: DEFAULT_GENERATIONS, unless --minutes is the budget
    monkeypatch.setattr(settings_module, "DEFAULT_GENERATIONS", 2)
    tiny = {**TINY, "generations": None}
    said = [io.StringIO() for _ in range(3)]
    assert run(RunSettings(**tiny, out=str(tmp_path / "a")), out=said[0]).generations == 2
    timed = run(RunSettings(**tiny, minutes=0.05, out=str(tmp_path / "b")), out=said[1])
    assert timed.generations > 2
    both = RunSettings(**{**tiny, "generations": 2}, minutes=0.05, out=str(tmp_path / "c"))
    assert run(both, out=said[2]).generations == 2
    # the progress lines say "gen N of M" only where there is a limit M
    lines = [[x for x in s.getvalue().splitlines() if x.startswith("gen ")] for s in said]
    assert all(" of 2 " in x for x in lines[0] + lines[2]) and lines[0] and lines[2]
    assert lines[1] and not any(" of " in x for x in lines[1])
