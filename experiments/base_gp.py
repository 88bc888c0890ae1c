"""Base GP: the plain set (Table 1), first with the point-system fitness, then the staged one.

Each phase is a run of its own (folders ``OUT/points`` and ``OUT/staged``) with
half the ``--minutes`` budget. Run as ``python experiments/base_gp.py`` or
``python -m scoop experiments/base_gp.py``.
"""

import dataclasses
import os

from soldier_deap.argtypes import OneLineParser
from soldier_deap.cli import report_errors
from soldier_deap.evolution.checkpoint import read_checkpoint
from soldier_deap.evolution.folders import add_folder_arguments
from soldier_deap.evolution.options import add_run_arguments
from soldier_deap.evolution.parallel import exit_status
from soldier_deap.evolution.run import run
from soldier_deap.evolution.settings import RunSettings


def main(argv=None):
    parser = OneLineParser(description=__doc__)
    add_folder_arguments(add_run_arguments(parser, set_name="plain", fitness="points"))
    for action in parser._actions:  # what the phases do with these two options
        if action.dest == "fitness":
            action.help = "not used: by default and whatever is given, the first phase"
            action.help += " uses points, the second staged"
        elif action.dest == "out":
            action.help = "output folder of the two phases, OUT/points and OUT/staged (default"
            action.help += " runs/base_gp-SEED)"
    return report_errors(lambda: _phases(parser.parse_args(argv)), parser.prog)


def _phases(args):
    settings = RunSettings.from_namespace(args)
    out = settings.out or os.path.join("runs", f"base_gp-{settings.seed}")
    if settings.minutes:
        settings = dataclasses.replace(settings, minutes=settings.minutes / 2)
    for fitness in ("points", "staged"):
        settings = dataclasses.replace(settings, fitness=fitness, out=os.path.join(out, fitness))
        print(f"== base GP, {fitness} fitness -> {settings.out}", flush=True)
        if run(settings).get("interrupted"):
            return 130
        # the second phase: a new run, with the first's budget (a resumed first phase's too)
        minutes = read_checkpoint(os.path.join(settings.out, "checkpoint.json"))["meta"]["minutes"]
        settings = dataclasses.replace(settings, resume=None, minutes=minutes)
    return 0


if __name__ == "__main__":
    # SCOOP drops the status and prints SystemExit as a traceback: parallel.exit_status
    exit_status(main())
