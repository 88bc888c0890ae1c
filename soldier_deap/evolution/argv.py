"""A run's settings as command-line options, and back.

:func:`command_line` writes settings (:class:`~.settings.RunSettings` fields)
as the options that give them (what a study's record keeps, so that the run
can be made again), and :func:`given_options` reads the settings that some
options give; both go through :func:`settings_parser`, the parser of every
option of a run.
"""

import argparse

from soldier_deap.evolution.folders import add_folder_arguments
from soldier_deap.evolution.options import add_cgp_arguments, add_run_arguments


def settings_parser():
    """An ``argparse`` parser of every option of a run: every field of :class:`RunSettings`."""
    parser = argparse.ArgumentParser(add_help=False)
    add_run_arguments(parser)
    add_cgp_arguments(parser, context=None)  # no context: plain GP
    return add_folder_arguments(parser)


def _text(value):
    # an option's value as the command line writes it, read back to the same value
    if isinstance(value, tuple):
        return ",".join(map(str, value))
    if isinstance(value, float):
        short = f"{value:g}"
        return short if float(short) == value else repr(value)
    return str(value)


def command_line(fields):
    """The options that set ``fields`` (:class:`RunSettings` field -> value), in their order.

    What a record keeps of a run made from settings: a script's parser reads
    them back to the same values (``quiet=False`` and ``None``, the preset's,
    give no option). ``command_line({"seed": 3, "minutes": 4.0, "quiet": True})``
    is ``["--seed", "3", "--minutes", "4", "--quiet"]``.
    """
    actions = {action.dest: action for action in settings_parser()._actions}
    argv = []
    for name, value in fields.items():
        if name not in actions:
            raise ValueError(f"{name!r} is not a setting of a run")
        action = actions[name]
        flag = action.option_strings[0]
        if isinstance(action, argparse.BooleanOptionalAction):
            argv.append(flag if value else action.option_strings[1])
        elif action.nargs == 0:  # --quiet, --overwrite
            argv += [flag] if value else []
        elif value is not None:
            argv += [flag, _text(value)]
    return argv


def given_options(argv):
    """The settings that the options ``argv`` give (field -> value), and only those.

    The options are checked as the command line checks them (``ValueError``
    with argparse's message).
    """
    parser = settings_parser()
    for action in parser._actions:
        action.default = argparse.SUPPRESS  # an option not given sets nothing

    def error(message):
        raise ValueError(f"options {' '.join(argv)!r}: {message}")

    parser.error = error
    return vars(parser.parse_args(argv))
