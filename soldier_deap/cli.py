"""The ``soldier-deap`` command: ``evolve``, ``test``, ``maps``, ``show``, ``plot`` and ``replay``.

``soldier-deap test PROGRAM_FILE`` is the paper's test program: it plays many
battles of one behaviour (on battle indices no evolution run trains on,
:data:`soldier_deap.rng.TEST_FIRST_BATTLE` onwards) and prints the four rates
with their 95% Wilson intervals.
"""

import json
import os
import sys

from soldier_deap import rng, scores
from soldier_deap.arena import DEFAULT_MAP, get_arena, load_map, shipped_maps
from soldier_deap.argtypes import (
    MAX_SHOW_BATTLES,
    MAX_TEST_BATTLES,
    OneLineParser,
    bounded_int,
    delay,
)
from soldier_deap.argtypes import seed as seed_type
from soldier_deap.atomic import dumps, from_strict_json, read_input
from soldier_deap.errors import report_errors
from soldier_deap.programs.files import (
    BehaviourFileError,
    behaviour_text,
    example_names,
    load_behaviour,
)
from soldier_deap.review.testing import test_behaviour

DEFAULT_TEST_BATTLES = 400_000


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
        print(dumps(out, indent=2))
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
    print(f"best program saved in {result.best_file}; run folder {result.folder}")
    return 130 if result.interrupted else 0


def _cmd_show(args):
    _check_outputs(("--tree", args.tree), ("--simplify", args.simplify))
    behaviour = load_behaviour(args.program)
    counts = None
    if args.battles:
        from soldier_deap.engine.play import play

        arena = get_arena(args.map)
        trees, selector = behaviour.for_arena(arena)
        _, counts = play(
            trees, arena, seed=args.seed, battles=args.battles, pset=behaviour.pset(),
            selector=selector, first_battle=rng.TEST_FIRST_BATTLE, hit_counts=True,
        )  # fmt: skip
        counts = counts if isinstance(counts, list) else [counts]
    if args.engagements:
        from soldier_deap.review.engagements import engagement_table, engagements

        summary = engagements(behaviour, get_arena(args.map), args.seed, args.engagements)
        print(f"how {args.engagements} test battles on {args.map} began (seed {args.seed}):")
        print(engagement_table(summary))
    if not (args.listing or args.introns or args.tree or args.simplify):
        if not args.engagements:
            print(behaviour_text(behaviour), end="")
        return 0
    if args.listing:
        from soldier_deap.review.listing import behaviour_listing

        print(behaviour_listing(behaviour, counts))
    if args.introns or args.tree or args.simplify:
        _show_introns(args, behaviour, counts)
    return 0


def _cmd_plot(args):
    from soldier_deap.review import plots

    if not args.out.endswith(".png"):
        raise BehaviourFileError(f"--out must name a .png file, got {args.out!r}")
    _check_outputs(("--out", args.out))
    source = args.source
    if not os.path.exists(source) and source not in example_names():
        # plot takes three kinds of source: a missing one names all three
        raise FileNotFoundError(
            f"no run folder, run log or behaviour file {source!r} (plot takes a run's"
            " folder, its log.jsonl, or a contextual behaviour file)"
        )
    if os.path.isdir(source):
        source = os.path.join(source, "log.jsonl")
    if source.endswith(".jsonl"):
        entries = _read_run_log(source)
        plots.plot_run(entries, args.out, title=os.path.dirname(os.path.abspath(source)))
        print(f"{len(entries)} generations plotted to {args.out}")
        return 0
    behaviour = load_behaviour(source)
    if behaviour.context is None:
        raise BehaviourFileError(f"{source}: gene usage needs a contextual behaviour (genes)")
    arena = get_arena(args.map)
    trees, selector = behaviour.for_arena(arena)
    counts = plots.gene_usage(trees, selector, arena, behaviour.pset(), args.seed, args.battles,
                              first_battle=rng.TEST_FIRST_BATTLE)  # fmt: skip
    if behaviour.context.has_points:
        labels = [f"gene {i + 1} at {behaviour.contexts_[i]}" for i in range(len(trees))]
    else:
        labels = list(behaviour.context.labels(arena))
    plots.plot_gene_usage(counts, arena, args.out, labels, title=f"{source} on {arena.map.name}")
    print(f"gene usage over {args.battles} battles plotted to {args.out}")
    return 0


def _read_run_log(path):
    entries = []
    try:
        text = read_input(path, "run log").decode("utf-8")
    except FileNotFoundError:
        raise FileNotFoundError(f"no run log {path!r}") from None
    except UnicodeDecodeError as error:
        raise BehaviourFileError(f"{path}: not UTF-8 text ({error.reason})") from None
    for number, line in enumerate(text.split("\n"), 1):
        if line.strip():
            try:
                entries.append(from_strict_json(json.loads(line)))
            except (json.JSONDecodeError, RecursionError) as error:
                raise BehaviourFileError(f"{path}:{number}: not a log line ({error})") from None
    if not entries:
        raise BehaviourFileError(f"{path}: the log holds no generation")
    return entries


def _show_introns(args, behaviour, counts):
    from soldier_deap.programs.files import Behaviour, save_behaviour
    from soldier_deap.review.introns import intron_report, simplify
    from soldier_deap.review.listing import gene_order
    from soldier_deap.review.tree_picture import draw_tree

    if counts is None:
        raise BehaviourFileError("--introns, --tree and --simplify need hit counts: --battles N")
    # play order -> file order (rooms and stages are played in the selector's order)
    by_file = [None] * len(behaviour.trees)
    for played, in_file in enumerate(gene_order(behaviour)):
        by_file[in_file] = counts[played]
    pset = behaviour.pset()
    simplified = []
    for i, tree in enumerate(behaviour.trees):
        name = f"gene {behaviour.contexts_[i]}" if behaviour.context is not None else "program"
        if args.introns:
            print(f"== {name}")
            print(intron_report(tree, pset, by_file[i]))
        if args.tree:
            root, ext = os.path.splitext(args.tree)
            path = args.tree if len(behaviour.trees) == 1 else f"{root}-gene{i + 1}{ext}"
            draw_tree(tree, by_file[i], path, title=f"{behaviour.source}: {name}")
            print(f"tree picture written to {path}")
        simplified.append(simplify(tree, pset, by_file[i]))
    if args.simplify:
        lean = Behaviour(
            behaviour.set_name, simplified, args.simplify,
            behaviour.comments + [f"simplified: never-evaluated nodes over {args.battles} battles"],
            behaviour.context, behaviour.contexts_,
        )  # fmt: skip
        save_behaviour(args.simplify, None, lean.set_name, text=behaviour_text(lean))
        print(f"simplified behaviour written to {args.simplify}")


def _replay_checks(args):
    """Check the replay options before any battle is played; return ``(kind, steps)``."""
    from soldier_deap.review.battle_log import PICKS

    if args.pick is not None and args.pick not in PICKS:
        raise ValueError(f"unknown --pick {args.pick!r} (picks: {', '.join(PICKS)})")
    kind = None
    if args.out is not None:
        kind = os.path.splitext(args.out)[1].lower()[1:]
        if kind not in ("gif", "png"):
            raise ValueError(
                f"--out {args.out!r}: the file must end in .gif (an animation) "
                "or .png (a strip of chosen steps)"
            )
    if args.out is None and not args.ascii and args.log is None:
        raise ValueError("nothing to write: give --out FILE.gif|FILE.png, --ascii or --log FILE")
    if args.delay is not None and (not args.ascii or args.delay < 0):
        raise ValueError("--delay is seconds >= 0 between the frames of --ascii")
    steps = None
    if args.steps is not None:
        if kind != "png":
            raise ValueError("--steps chooses the panels of a PNG strip: give --out FILE.png")
        try:
            steps = [int(word) for word in args.steps.split(",")]
        except ValueError:
            raise ValueError(
                f"--steps takes step numbers separated by commas, like 1,5,10; got {args.steps!r}"
            ) from None
    _check_outputs(("--out", args.out), ("--log", args.log))
    return kind, steps


def _check_outputs(*options):
    """Refuse, before any work, output paths that cannot be written: a folder, no folder."""
    for option, path in options:
        if path is None:
            continue
        if os.path.isdir(path):
            raise ValueError(f"{option} {path}: a folder, not a file to write")
        folder = os.path.dirname(os.path.abspath(path))
        if not os.path.isdir(folder):
            raise FileNotFoundError(f"no folder {folder!r} to write {path!r} in")


def _cmd_replay(args):
    from soldier_deap.review import battle_log as logs
    from soldier_deap.review import replay

    kind, steps = _replay_checks(args)
    behaviour = load_behaviour(args.behaviour)
    arena = get_arena(args.map)
    how = ""
    if args.battle is not None:
        index = args.battle
    elif args.pick is not None:
        index, _ = logs.find_battle(behaviour, arena, args.seed, args.pick)
        what = {"first-perfect": "first perfect win"}.get(args.pick, args.pick.replace("-", " "))
        how = f", the {what} of the test battles"
    else:
        index = rng.TEST_FIRST_BATTLE
    events = logs.battle_log(behaviour, arena, args.seed, index)
    outcome = events[-1]["outcome"]
    if args.pick is not None and not logs.PICKS[args.pick](logs.log_record(events)):
        raise RuntimeError(f"the engines disagree on battle {index}: {outcome}")
    if kind == "png":
        steps = replay.check_steps(
            events, steps if steps is not None else replay.default_steps(events)
        )
    offset = index - rng.TEST_FIRST_BATTLE
    name = f"{index} (2**40+{offset})" if offset >= 0 else str(index)
    print(
        f"{args.behaviour} on map {arena.map.name}, seed {args.seed}: battle {name}{how}: "
        f"{outcome['result']} at step {outcome['steps']}, hits given {outcome['hits_given']}, "
        f"taken {outcome['hits_taken']}"
    )
    if args.log is not None:
        logs.write_log(args.log, events)
        print(f"log of {len(events)} steps (the start included) written to {args.log}")
    if kind == "gif":
        frames = replay.save_gif(args.out, events, arena)
        print(f"GIF of {frames} frames written to {args.out}")
    elif kind == "png":
        width, height = replay.save_strip(args.out, events, steps, arena)
        print(
            f"strip of steps {','.join(map(str, steps))} ({width}x{height}) written to {args.out}"
        )
    if args.ascii:
        from soldier_deap.review.ascii import play_ascii

        play_ascii(events, arena.map, 0.25 if args.delay is None else args.delay)
    return 0


def build_parser():
    """Return the ``argparse`` parser of the ``soldier-deap`` command."""
    parser = OneLineParser(
        prog="soldier-deap", description="Evolve and test close-combat soldier behaviours."
    )
    from soldier_deap import __version__

    parser.add_argument("--version", action="version", version=f"soldier-deap {__version__}")
    sub = parser.add_subparsers(
        dest="command", required=True, help="the command (soldier-deap COMMAND --help: its options)"
    )

    test = sub.add_parser("test", help="play many battles of a behaviour, print the four rates")
    test.add_argument(
        "program", help=f"behaviour file, or a shipped example: {', '.join(example_names())}"
    )
    test.add_argument(
        "--map", default=DEFAULT_MAP, help="shipped map name or map file (default %(default)s)"
    )
    test.add_argument(
        "--battles",
        type=bounded_int(1, MAX_TEST_BATTLES),
        default=DEFAULT_TEST_BATTLES,
        help="test battles to play (default %(default)s)",
    )
    test.add_argument(
        "--seed", type=seed_type, default=0, help="the battles' seed, below 2**64 (default 0)"
    )
    test.add_argument(
        "--engine",
        choices=("fast", "reference"),
        default="fast",
        help="fast (numba) or reference (plain Python): the same battles (default fast)",
    )
    test.add_argument("--json", action="store_true", help="print one JSON object")
    test.add_argument("--quiet", action="store_true", help="no progress bar")
    test.set_defaults(run=_cmd_test)

    maps = sub.add_parser("maps", help="list the shipped maps, or show one")
    maps.add_argument(
        "name", nargs="?", help="a shipped map name or a map file (default: list the shipped maps)"
    )
    maps.set_defaults(run=_cmd_maps)

    evolve = sub.add_parser(
        "evolve", help="evolve a behaviour (GP), test its best soldier, plot the run"
    )
    from soldier_deap.evolution.options import add_run_arguments

    # the typed set with SNEAK_UP: its soldiers are the strongest the study found
    # (15-minute runs, seeds 501-505: docs/quality.md, session 14)
    add_run_arguments(evolve, set_name="typed-sneak")
    from soldier_deap.evolution.folders import add_folder_arguments

    add_folder_arguments(evolve)
    evolve.set_defaults(run=_cmd_evolve)

    show = sub.add_parser("show", help="print a behaviour, its listing, introns, tree picture")
    show.add_argument("program", help="behaviour file, or a shipped example")
    show.add_argument("--listing", action="store_true", help="an indented, readable listing")
    show.add_argument(
        "--battles",
        type=bounded_int(0, MAX_SHOW_BATTLES),
        default=0,
        help="hit counts over this many test battles (default 0: none; --introns, --tree and"
        " --simplify need them)",
    )
    show.add_argument(
        "--map",
        default=DEFAULT_MAP,
        help="map of the battles of --battles and --engagements (default %(default)s)",
    )
    show.add_argument(
        "--seed",
        type=seed_type,
        default=0,
        help="seed of the battles of --battles and --engagements (default 0)",
    )
    show.add_argument("--introns", action="store_true", help="nodes never evaluated")
    show.add_argument(
        "--tree",
        metavar="PNG",
        help="draw the tree, shaded by hit counts, into this PNG file (default: no picture)",
    )
    show.add_argument(
        "--simplify",
        metavar="FILE",
        help="write it without its introns into FILE (default: nothing written)",
    )
    show.add_argument(
        "--engagements",
        type=bounded_int(0, MAX_SHOW_BATTLES),
        default=0,
        metavar="N",
        help="how N test battles began: who fired first, from how far, and how they ended"
        " (default 0: none)",
    )
    show.set_defaults(run=_cmd_show)

    plot = sub.add_parser("plot", help="plot a run from its log, or where a behaviour's genes run")
    plot.add_argument("source", help="a run's log.jsonl or folder, or a contextual behaviour")
    plot.add_argument("--out", required=True, metavar="PNG", help="the PNG file to write")
    plot.add_argument(
        "--map", default=DEFAULT_MAP, help="map of gene usage's battles (default %(default)s)"
    )
    plot.add_argument(
        "--seed", type=seed_type, default=0, help="seed of gene usage's battles (default 0)"
    )
    plot.add_argument(
        "--battles",
        type=bounded_int(1, MAX_SHOW_BATTLES),
        default=500,
        help="test battles of gene usage (default %(default)s)",
    )
    plot.set_defaults(run=_cmd_plot)

    replay = sub.add_parser(
        "replay", help="replay one battle exactly: a GIF, a PNG strip, ASCII frames, a log"
    )
    replay.add_argument("behaviour", help="behaviour file, or a shipped example")
    replay.add_argument(
        "--map", default=DEFAULT_MAP, help="shipped map name or map file (default %(default)s)"
    )
    replay.add_argument(
        "--seed", type=seed_type, default=0, help="the battles' seed, below 2**64 (default 0)"
    )
    which = replay.add_mutually_exclusive_group()
    which.add_argument(
        "--battle", type=seed_type, help="battle index, below 2**64 (default: the first test one)"
    )
    which.add_argument(
        "--pick",
        help="the first test battle that is a loss, perfect win, win or draw: "
        "first-loss, first-perfect, first-win, first-draw (default: none; see --battle)",
    )
    replay.add_argument(
        "--out",
        help="write FILE.gif (every step) or FILE.png (a strip of --steps) (default: none)",
    )
    replay.add_argument("--steps", help="the PNG strip's steps, e.g. 0,5,10 (default: 8 spread)")
    replay.add_argument("--ascii", action="store_true", help="print the steps as ASCII frames")
    replay.add_argument(
        "--delay", type=delay, help="seconds between ASCII frames (default 0.25; with --ascii)"
    )
    replay.add_argument(
        "--log", help="write the battle log, JSON Lines, to this file (default: none)"
    )
    replay.set_defaults(run=_cmd_replay)
    return parser


def main(argv=None):
    """Run the command line; return the exit status (2 for bad input, named in the message)."""
    parser = build_parser()
    return report_errors(lambda: _dispatch(parser.parse_args(argv)))


def _dispatch(args):
    return args.run(args)


if __name__ == "__main__":
    sys.exit(main())
