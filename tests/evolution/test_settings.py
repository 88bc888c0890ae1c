"""A run as a dataclass: RunSettings is the command line's settings, and runs the same."""

import dataclasses

import pytest

import soldier_deap
from soldier_deap.evolution import folders, options
from soldier_deap.evolution.checkpoint import read_checkpoint
from soldier_deap.evolution.options import settings_parser, technique_parser
from soldier_deap.evolution.run import run
from soldier_deap.evolution.settings import DEFAULTS, RunSettings
from soldier_deap.evolution.techniques import TECHNIQUES, script_fitness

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
