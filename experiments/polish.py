"""Polish a behaviour by hand: race every guard edit of its program, as ``--polish`` does.

    python experiments/polish.py champion_typed

lists the guard edits of a one-program behaviour (any set;
``soldier_deap.programs.neighbours``), races them on common battles of the
polishing block (``soldier_deap.evolution.polish``: 200, 2,000, 20,000
battles by default, ``--battles``), prints what won, and tests the program
and the winner on ``--test-battles`` test battles. ``--out FILE`` saves the
winner as a behaviour file; ``--json FILE`` writes the figures.
"""

import argparse
import dataclasses
import sys

from soldier_deap import scores
from soldier_deap.arena import DEFAULT_MAP, get_arena
from soldier_deap.argtypes import non_negative_int, positive_int
from soldier_deap.atomic import write_json
from soldier_deap.evolution import polish
from soldier_deap.evolution.evaluate import EvalSpec
from soldier_deap.programs.files import load_behaviour, save_behaviour
from soldier_deap.review.testing import test_behaviour
from soldier_deap.rules import DEFAULT_RULES


def main(argv=None):
    """Polish ``argv``'s behaviour; return the exit status."""
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("behaviour", help="a behaviour file or shipped example name")
    parser.add_argument(
        "--battles", type=positive_int, default=200, help="the race's first stage (default 200)"
    )
    parser.add_argument(
        "--fitness",
        default="staged-wins",
        choices=tuple(scores.FITNESSES),
        help="what the race compares (default staged-wins, the strong preset's)",
    )
    parser.add_argument("--seed", type=non_negative_int, default=0, help="battle seed (default 0)")
    parser.add_argument("--map", default=DEFAULT_MAP, help=f"map (default {DEFAULT_MAP})")
    parser.add_argument(
        "--test-battles",
        type=non_negative_int,
        default=100_000,
        help="test battles of the program and the winner (default 100000)",
    )
    parser.add_argument(
        "--out", default=None, metavar="FILE", help="save the winner here (default: not saved)"
    )
    parser.add_argument(
        "--json", default=None, metavar="FILE", help="write the figures here (default: none)"
    )
    args = parser.parse_args(argv)
    behaviour = load_behaviour(args.behaviour)
    if behaviour.context is not None:
        parser.error(f"{args.behaviour}: a contextual soldier; polish takes a single program")
    arena = get_arena(args.map)
    pset = behaviour.pset()
    spec = EvalSpec.make(behaviour.set_name, args.fitness, arena, DEFAULT_RULES, args.seed, 1)
    stages = polish.race_stages(args.battles)
    tree, report = polish.polish(behaviour.tree, None, spec, pset, 0, DEFAULT_RULES, stages=stages)
    print(f"{args.behaviour}: {report.text()}")
    figures = {"behaviour": args.behaviour, "map": args.map, "polish": report.text()}
    if args.test_battles:
        for label, program in (("program", behaviour.tree), ("winner", tree)):
            edited = dataclasses.replace(behaviour, trees=[program])
            rates = scores.rates(test_behaviour(edited, arena, args.test_battles, 0, bar=False))
            figures[label] = rates
            line = ", ".join(
                f"{k} {100 * rates[k]['rate']:.1f}"
                for k in ("success", "perfect", "found", "killed")
            )
            print(f"  {label} on {args.test_battles} test battles: {line}")
    if args.out:
        save_behaviour(args.out, tree, behaviour.set_name, [f"polished: {report.text()}"])
        print(f"  saved in {args.out}")
    if args.json:
        write_json(args.json, figures)
    return 0


if __name__ == "__main__":
    sys.exit(main())
