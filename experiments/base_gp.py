"""Base GP: the plain set (Table 1), first with the point-system fitness, then the staged one.

Each phase is a run of its own (folders ``OUT/points`` and ``OUT/staged``) with
half the ``--minutes`` budget. Run as ``python experiments/base_gp.py`` or
``python -m scoop experiments/base_gp.py``.
"""

import dataclasses
import os

from soldier_deap.argtypes import OneLineParser
from soldier_deap.errors import report_errors
from soldier_deap.evolution.checkpoint import read_checkpoint
from soldier_deap.evolution.folders import add_folder_arguments
from soldier_deap.evolution.options import add_run_arguments
from soldier_deap.evolution.parallel import exit_status
from soldier_deap.evolution.run import run
from soldier_deap.evolution.settings import RunSettings
from soldier_deap.evolution.techniques import TECHNIQUES, script_settings

PHASES = ("plain-points", "plain-staged")
"""The two phases' techniques (:data:`TECHNIQUES`): their set and fitnesses."""


def main(argv=None):
    parser = OneLineParser(description=__doc__)
    own = script_settings(TECHNIQUES[PHASES[0]])
    add_folder_arguments(add_run_arguments(parser, own["set_name"], own["fitness"]))
    first, second = (TECHNIQUES[name].fitness for name in PHASES)
    for action in parser._actions:  # what the phases do with these two options
        if action.dest == "fitness":
            action.help = "not used: by default and whatever is given, the first phase"
            action.help += f" uses {first}, the second {second}"
        elif action.dest == "out":
            action.help = f"output folder of the two phases, OUT/{first} and OUT/{second}"
            action.help += " (default runs/base_gp-SEED)"
    return report_errors(lambda: _phases(parser.parse_args(argv)), parser.prog)


def _phases(args):
    settings = RunSettings.from_namespace(args)
    out = settings.out or os.path.join("runs", f"base_gp-{settings.seed or 0}")
    if settings.minutes:
        settings = dataclasses.replace(settings, minutes=settings.minutes / 2)
    for name in PHASES:
        fitness = TECHNIQUES[name].fitness
        settings = dataclasses.replace(settings, fitness=fitness, out=os.path.join(out, fitness))
        print(f"== base GP, {fitness} fitness -> {settings.out}", flush=True)
        if run(settings).interrupted:
            return 130
        # the second phase: a new run, with the first's budget (a resumed first phase's too)
        minutes = read_checkpoint(os.path.join(settings.out, "checkpoint.json"))["meta"]["minutes"]
        settings = dataclasses.replace(settings, resume=None, minutes=minutes)
    return 0


if __name__ == "__main__":
    # SCOOP drops the status and prints SystemExit as a traceback: parallel.exit_status
    exit_status(main())
