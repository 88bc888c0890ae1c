"""A run as a dataclass: RunSettings is the command line's settings, and runs the same."""

import dataclasses

import pytest

from soldier_deap.evolution.checkpoint import read_checkpoint
from soldier_deap.evolution.options import RunSettings, technique_parser
from soldier_deap.evolution.run import run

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
