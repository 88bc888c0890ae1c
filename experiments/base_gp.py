"""Base GP: the plain set (Table 1), first with the point-system fitness, then the staged one.

Each phase is a run of its own (folders ``OUT/points`` and ``OUT/staged``) with
half the ``--minutes`` budget. Run as ``python experiments/base_gp.py`` or
``python -m scoop experiments/base_gp.py``.
"""

import argparse
import os
import sys

from soldier_deap.evolution.checkpoint import CheckpointError
from soldier_deap.evolution.run import add_run_arguments, run


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__)
    add_run_arguments(parser, set_name="plain", fitness="points")
    args = parser.parse_args(argv)
    out = args.out or os.path.join("runs", f"base_gp-{args.seed}")
    if args.minutes:
        args.minutes /= 2
    try:
        for fitness in ("points", "staged"):
            args.fitness, args.out = fitness, os.path.join(out, fitness)
            print(f"== base GP, {fitness} fitness -> {args.out}", flush=True)
            run(args)
            args.resume = None
    except CheckpointError as error:
        print(f"error: {error}", file=sys.stderr)
        return 2
    return 0


if __name__ == "__main__":
    status = main()
    if status:  # a plain exit: SCOOP reports SystemExit(0) as an error
        sys.exit(status)
