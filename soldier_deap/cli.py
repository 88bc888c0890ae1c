"""The ``soldier-deap`` command: ``evolve``, ``test``, ``maps`` and ``show``.

``soldier-deap test PROGRAM_FILE`` is the paper's test program: it plays many
battles of one behaviour (on battle indices no evolution run trains on,
:data:`soldier_deap.rng.TEST_FIRST_BATTLE` onwards) and prints the four rates
with their 95% Wilson intervals.
"""

import argparse
import json
import sys

from soldier_deap import rng, scores
from soldier_deap.arena import DEFAULT_MAP, MapError, get_arena, load_map, shipped_maps
from soldier_deap.argtypes import non_negative_int, positive_int
from soldier_deap.programs.files import BehaviourFileError, example_names, load_behaviour
from soldier_deap.programs.parse import ProgramSyntaxError
from soldier_deap.records import Outcomes
from soldier_deap.rules import DEFAULT_RULES

DEFAULT_TEST_BATTLES = 400_000


def test_behaviour(behaviour, arena, battles, seed, engine="fast", rules=DEFAULT_RULES, bar=True):
    """Play ``battles`` test battles of ``behaviour`` and return their ``scores.Tally``."""
    first = rng.TEST_FIRST_BATTLE
    pset = behaviour.pset(rules)
    trees, selector = behaviour.for_arena(arena, rules)
    if engine == "reference":
        from soldier_deap.engine.reference import play_reference

        indices = range(first, first + battles)
        if bar:
            indices = _progress(indices, battles)
        records = play_reference(trees, pset, arena, rules, seed, indices, selector)
        return scores.Tally.from_outcomes(Outcomes.from_records(records), rules)
    from soldier_deap.engine.play import tally

    progress = None
    if bar:
        from tqdm import tqdm

        progress_bar = tqdm(total=battles, unit="battle", unit_scale=True, file=sys.stderr)

        def progress(done):
            progress_bar.update(done)

    try:
        return tally(
            trees,
            arena,
            rules,
            seed,
            battles,
            pset=pset,
            selector=selector,
            first_battle=first,
            progress=progress,
        )
    finally:
        if bar:
            progress_bar.close()


def _progress(iterable, total):
    from tqdm import tqdm

    return tqdm(iterable, total=total, unit="battle", unit_scale=True, file=sys.stderr)


def _cmd_test(args):
    behaviour = load_behaviour(args.program)
    arena = get_arena(args.map)
    tally = test_behaviour(
        behaviour, arena, args.battles, args.seed, args.engine, bar=not args.quiet
    )
    if args.json:
        out = scores.summary(tally)
        out.update(program=args.program, set=behaviour.set_name, map=arena.map.name)
        out.update(seed=args.seed, engine=args.engine, first_battle=rng.TEST_FIRST_BATTLE)
        print(json.dumps(out, indent=2))
    else:
        print(
            f"{args.program} ({behaviour.set_name} set) on map {arena.map.name}, seed {args.seed}"
        )
        print(scores.format_rates(tally))
    return 0


def _cmd_maps(args):
    if args.name is None:
        for name in shipped_maps():
            game_map = load_map(name)
            letters = "".join(game_map.room_letters)
            floor = game_map.floor_count
            print(f"{name:12s} {floor} floor cells, rooms {letters}")
        return 0
    game_map = load_map(args.name)
    print(f"# {game_map.name}: {game_map.floor_count} floor cells")
    print(game_map.text, end="")
    return 0


def _cmd_evolve(args):
    from soldier_deap.evolution.run import run

    result = run(args)
    print(f"best program saved in {result.get('best_file')}; run folder {result['folder']}")
    return 0


def _cmd_show(args):
    behaviour = load_behaviour(args.program)
    print(f"# set: {behaviour.set_name}")
    if behaviour.context is not None:
        print(f"# context: {behaviour.context.to_text()}")
    for i, tree in enumerate(behaviour.trees):
        where = f"gene {behaviour.contexts_[i]}: " if behaviour.context is not None else ""
        print(f"# {len(tree)} nodes, height {tree.height}")
        print(f"{where}{tree}")
    return 0


def build_parser():
    """Return the ``argparse`` parser of the ``soldier-deap`` command."""
    parser = argparse.ArgumentParser(
        prog="soldier-deap", description="Evolve and test close-combat soldier behaviours."
    )
    sub = parser.add_subparsers(dest="command", required=True)

    test = sub.add_parser("test", help="play many battles of a behaviour, print the four rates")
    test.add_argument(
        "program", help=f"behaviour file, or a shipped example: {', '.join(example_names())}"
    )
    test.add_argument("--map", default=DEFAULT_MAP, help="shipped map name or map file")
    test.add_argument("--battles", type=positive_int, default=DEFAULT_TEST_BATTLES)
    test.add_argument("--seed", type=non_negative_int, default=0)
    test.add_argument("--engine", choices=("fast", "reference"), default="fast")
    test.add_argument("--json", action="store_true", help="print one JSON object")
    test.add_argument("--quiet", action="store_true", help="no progress bar")
    test.set_defaults(run=_cmd_test)

    maps = sub.add_parser("maps", help="list the shipped maps, or show one")
    maps.add_argument("name", nargs="?", help="a shipped map name or a map file")
    maps.set_defaults(run=_cmd_maps)

    evolve = sub.add_parser(
        "evolve", help="evolve a behaviour (GP), test its best soldier, plot the run"
    )
    from soldier_deap.evolution.run import add_run_arguments

    add_run_arguments(evolve)
    evolve.set_defaults(run=_cmd_evolve)

    show = sub.add_parser("show", help="print a behaviour's program(s)")
    show.add_argument("program")
    show.set_defaults(run=_cmd_show)
    return parser


def main(argv=None):
    """Run the command line; return the exit status (2 for bad input, named in the message)."""
    args = build_parser().parse_args(argv)
    try:
        return args.run(args)
    except (MapError, ProgramSyntaxError, BehaviourFileError, FileNotFoundError) as error:
        print(f"soldier-deap: error: {error}", file=sys.stderr)
        return 2
    except ValueError as error:  # checkpoints and settings: the message names the value
        print(f"soldier-deap: error: {error}", file=sys.stderr)
        return 2
    except KeyboardInterrupt:
        print("soldier-deap: interrupted", file=sys.stderr)
        return 130


if __name__ == "__main__":
    sys.exit(main())
