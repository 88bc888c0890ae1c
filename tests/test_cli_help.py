"""Every command-line option has a help, and the help states its default (issue 12, item 6).

The parsers walked: ``soldier-deap`` (every command), each technique's
(:func:`~soldier_deap.evolution.options.technique_parser`), the one
``experiments/quality.py`` builds for its runs, and the parser of every script
in ``experiments/`` and ``benchmarks/``, caught as the script, run as
``__main__``, is about to parse its command line (nothing of the script runs).
"""

import argparse
import glob
import os
import runpy
import sys

import pytest

from soldier_deap.cli import build_parser
from soldier_deap.evolution import presets
from soldier_deap.evolution.options import (
    add_cgp_arguments,
    add_run_arguments,
    technique_parser,
)
from soldier_deap.evolution.techniques import TECHNIQUES

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
SCRIPTS = sorted(
    os.path.relpath(path, ROOT)
    for folder in ("experiments", "benchmarks")
    for path in glob.glob(os.path.join(ROOT, folder, "*.py"))
)


class _Parsing(BaseException):
    """Raised instead of parsing; not an ``Exception``, so ``report_errors`` lets it by."""

    def __init__(self, parser):
        super().__init__(parser.prog)
        self.parser = parser


def _script_parser(path, monkeypatch):
    def caught(self, args=None, namespace=None):
        raise _Parsing(self)

    monkeypatch.setattr(argparse.ArgumentParser, "parse_known_args", caught)
    monkeypatch.setattr(sys, "argv", [path])
    with pytest.raises(_Parsing) as parsing:
        runpy.run_path(os.path.join(ROOT, path), run_name="__main__")
    return parsing.value.parser


def _library_parsers():
    yield "soldier-deap", build_parser()
    for name in TECHNIQUES:
        yield f"technique_parser({name!r})", technique_parser(name)
    # experiments/quality.py's parser of one run: plain GP unless a configuration names contexts
    run_parser = add_cgp_arguments(add_run_arguments(argparse.ArgumentParser()), context=None)
    yield "quality.py's run parser", run_parser


def _actions(name, parser):
    """``(parser name, owning parser, action)`` of every action, commands' parsers included."""
    for action in parser._actions:
        if isinstance(action, (argparse._HelpAction, argparse._VersionAction)):
            continue
        yield name, parser, action
        if isinstance(action, argparse._SubParsersAction):
            for command in action._choices_actions:  # the list of commands in the help
                yield f"{name} (commands)", parser, command
            for command, sub in action.choices.items():
                yield from _actions(f"{name} {command}", sub)


def _label(action):
    return "/".join(action.option_strings) or action.dest or action.metavar


def _missing_help(name, parser):
    return [
        f"{where}: {_label(action)} has no help"
        for where, _, action in _actions(name, parser)
        if not (action.help or "").strip()
    ]


def _missing_default(name, parser):
    """The options whose help does not say what they are when not given."""
    missing = []
    for where, owner, action in _actions(name, parser):
        if action.help == argparse.SUPPRESS or action.required:
            continue
        flag = action.nargs == 0 and not isinstance(action, argparse.BooleanOptionalAction)
        if flag or isinstance(action, argparse._SubParsersAction):
            continue  # store_true and the like: off unless given
        if not action.option_strings and action.nargs not in ("?", "*"):
            continue  # a required positional
        shown = owner._get_formatter()._expand_help(action) if action.help else ""
        if "default" not in shown or "(default: None)" in shown:
            missing.append(f"{where}: {_label(action)} help states no default: {shown!r}")
    return missing


def _check(name, parser):
    missing = _missing_help(name, parser) + _missing_default(name, parser)
    assert not missing, "\n".join(missing)


LIBRARY = dict(_library_parsers())


@pytest.mark.parametrize("name", list(LIBRARY))
def test_every_option_of_the_package_has_a_help_with_its_default(name):
    _check(name, LIBRARY[name])


@pytest.mark.parametrize("path", SCRIPTS)
def test_every_option_of_each_script_has_a_help_with_its_default(path, monkeypatch):
    _check(path, _script_parser(path, monkeypatch))


def test_the_checks_name_the_parser_and_the_option():
    parser = argparse.ArgumentParser()
    parser.add_argument("--bare", default=3)
    parser.add_argument("--silent", default=None, help="a help, and nothing more")
    parser.add_argument("--said", default=3, help="three (default %(default)s)")
    parser.add_argument("--flag", action="store_true", help="off unless given")
    assert _missing_help("p", parser) == ["p: --bare has no help"]
    assert _missing_default("p", parser) == [
        "p: --bare help states no default: ''",
        "p: --silent help states no default: 'a help, and nothing more'",
    ]
    noisy = argparse.ArgumentParser(formatter_class=argparse.ArgumentDefaultsHelpFormatter)
    noisy.add_argument("--out", help="a file")
    assert _missing_default("n", noisy) == [
        "n: --out help states no default: 'a file (default: None)'"
    ]


def test_a_preset_option_gives_every_presets_value():
    options = {action.dest: action.help for action in technique_parser("cgp-auto-xy")._actions}
    by_set = {dest for settings in presets.SET_PRESETS.values() for dest in settings}
    for dest in presets.PRESETS[presets.DEFAULT_PRESET]:
        values = {name: settings[dest] for name, settings in presets.PRESETS.items()}
        if len(set(values.values())) == 1 and dest not in by_set:
            shown = [f"default {values[presets.DEFAULT_PRESET]} under every --preset"]
        else:
            shown = [f"{name} {value}" for name, value in values.items()]
        assert "default from --preset" in options[dest] or len(shown) == 1, dest
        for words in shown:
            assert words in options[dest], (dest, words, options[dest])
