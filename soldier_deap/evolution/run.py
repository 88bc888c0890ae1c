"""A whole GP run from the command line: evolve, checkpoint, test the best, plot.

Used by ``soldier-deap evolve`` and the scripts in ``experiments/``. A run
writes into its ``--out`` folder: ``checkpoint.json`` (every K generations and
on Ctrl-C), ``log.jsonl`` (one line per generation), ``best.txt`` (the best
program, a behaviour file), ``test.json`` (its test of 400,000 battles on
battle indices no run trains on) and ``progress.png`` (fitness and the four
rates over generations).
"""

import argparse
import os
import signal
import sys
import time

from soldier_deap import scores
from soldier_deap.arena import DEFAULT_MAP, get_arena
from soldier_deap.argtypes import (
    check_run_options,
    non_negative_int,
    one_line_errors,
    positive_int,
    positive_minutes,
    share,
)
from soldier_deap.atomic import dumps, write_json, write_text
from soldier_deap.evolution import folders, parallel, presets, selection
from soldier_deap.evolution.algorithms import describe, eaSoldier, new_state
from soldier_deap.evolution.cgp import CGPConfig, cgp_extra_step, make_cgp_toolbox, tied_toolbox
from soldier_deap.evolution.checkpoint import (
    Pacer,
    check_same_run,
    last_write_seconds,
    load_checkpoint,
    logbook_entries,
    save_checkpoint,
)
from soldier_deap.evolution.evaluate import choose_champion
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.programs.files import format_genes, save_behaviour
from soldier_deap.rules import DEFAULT_RULES


def add_run_arguments(parser, set_name="stack", fitness=None):
    """Add the options of a GP run to an ``argparse`` parser.

    The search settings (``--fitness``, ``--selection``, ``--tournament``,
    ``--battles``, ``--islands``, ``--retest``) default to ``None`` and are
    filled from ``--preset`` by :func:`resolve_preset` (``fitness``, when given,
    is the script's own default and wins over the preset's).
    """
    parser.add_argument(
        "--set",
        dest="set_name",
        default=set_name,
        choices=("plain", "stack", "typed"),
        help=f"primitive set (default {set_name})",
    )
    parser.add_argument(
        "--preset",
        default=presets.DEFAULT_PRESET,
        choices=sorted(presets.PRESETS),
        help="search settings: 'paper' as the paper writes them, 'strong' the study's best"
        f" (docs/quality.md); options given here win (default {presets.DEFAULT_PRESET})",
    )
    parser.add_argument(
        "--fitness", default=fitness, choices=sorted(scores.FITNESSES), help="(from --preset)"
    )
    parser.add_argument(
        "--selection",
        default=None,
        choices=selection.SELECTIONS,
        help="parent selection (from --preset): tournament, double tournament (bloat"
        " control) or lexicase over the generation's battles",
    )
    parser.add_argument(
        "--tournament", type=positive_int, default=None, help="tournament size (from --preset)"
    )
    parser.add_argument(
        "--islands", type=positive_int, default=None, help="demes with ring migration"
    )
    parser.add_argument(
        "--migrate-every", type=positive_int, default=10, metavar="G", help="with --islands"
    )
    parser.add_argument(
        "--retest",
        type=non_negative_int,
        default=None,
        metavar="B",
        help="play the 10 best of each generation on B more battles (from --preset)",
    )
    parser.add_argument(
        "--population", type=positive_int, default=None, help="(from --preset: paper 2000)"
    )
    parser.add_argument(
        "--generations", type=positive_int, default=1000, help="most generations (default 1000)"
    )
    parser.add_argument(
        "--minutes", type=positive_minutes, default=None, help="stop after this long"
    )
    parser.add_argument(
        "--seed", type=non_negative_int, default=0, help="fixes the whole run (default 0)"
    )
    parser.add_argument(
        "--map",
        default=DEFAULT_MAP,
        help="shipped map name or map file; several, separated by commas, spread the"
        " battles of every evaluation evenly over them (the final test is on the first)",
    )
    parser.add_argument(
        "--out", default=None, help="output folder (default: a new runs/SET-FITNESS-SEED[-N])"
    )
    parser.add_argument(
        "--battles", type=positive_int, default=None, help="battles per evaluation (from --preset)"
    )
    parser.add_argument(
        "--elites",
        type=non_negative_int,
        default=1,
        help="best of the hall of fame copied into each new population (default 1)",
    )
    parser.add_argument(
        "--checkpoint-every",
        type=positive_int,
        default=1,
        metavar="K",
        help="a checkpoint after every K generations at most (default 1)",
    )
    parser.add_argument(
        "--checkpoint-share",
        type=share,
        default=0.05,
        metavar="F",
        help="checkpoints take at most this share of the run's time; 1: every K generations"
        " (default 0.05)",
    )
    parser.add_argument("--resume", default=None, metavar="FILE", help="continue a checkpoint")
    parser.add_argument("--workers", type=positive_int, default=1, help="processes without SCOOP")
    parser.add_argument(
        "--validation-battles",
        type=non_negative_int,
        default=5000,
        help="pick the champion among the hall of fame on N battles (0: its top)",
    )
    parser.add_argument(
        "--test-battles",
        type=non_negative_int,
        default=400_000,
        help="battles of the champion's final test (default 400000; 0: none)",
    )
    parser.add_argument(
        "--test-seed",
        type=non_negative_int,
        default=0,
        help="seed of the final test (its battles are never training battles)",
    )
    parser.add_argument("--quiet", action="store_true", help="no progress lines")
    return parser


def _budget(text):
    try:
        fixed, patience, most = (int(v) for v in text.split(","))
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"expected three integers FIXED,PATIENCE,MAX, got {text!r}"
        ) from None
    if min(fixed, patience, most) < 0:
        raise argparse.ArgumentTypeError(f"generation counts must be >= 0, got {text!r}")
    return fixed, patience, most


def _share(text):
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1), got {text!r}") from None
    if not 0.0 <= value < 1.0:
        raise argparse.ArgumentTypeError(f"expected a number in [0, 1), got {text!r}")
    return value


def add_cgp_arguments(parser, context="rooms", evolve_contexts=False):
    """Add the options of a contextual GP run to an ``argparse`` parser."""
    parser.add_argument(
        "--context", default=context, choices=("rooms", "stages", "nearest xy", "nearest generic")
    )
    parser.add_argument("--genes", type=positive_int, default=2, help="first genes (nearest)")
    parser.add_argument("--max-genes", type=positive_int, default=8)
    parser.add_argument(
        "--gene-start",
        choices=("random", "same"),
        default=CGPConfig.gene_start,
        help="new individuals: a random tree per gene, or one tree copied into every gene",
    )
    parser.add_argument(
        "--evolve-contexts", action=argparse.BooleanOptionalAction, default=evolve_contexts
    )
    parser.add_argument(
        "--warm-share",
        type=_share,
        default=CGPConfig.warm_share,
        metavar="S",
        help="share of the budget spent with genes tied to one tree (plain GP) before they"
        f" untie (default {CGPConfig.warm_share}; 0: contextual from the start)",
    )
    parser.add_argument("--specialize-every", type=non_negative_int, default=25, metavar="G")
    parser.add_argument("--refine-every", type=non_negative_int, default=25, metavar="G")
    parser.add_argument(
        "--specialize-start",
        choices=("random", "mutants"),
        default=None,
        help="specialization's candidates: random trees (the paper) or mutants of the gene"
        " that holds their context (from --preset)",
    )
    parser.add_argument(
        "--specialize-budget",
        type=_budget,
        default=(100, 200, 400),
        metavar="FIXED,PATIENCE,MAX",
        help="specialization: generations with fixed contexts, patience, most generations",
    )
    return parser


def map_names(text):
    """The maps of ``--map``: one name or file, or several separated by commas.

    Raises:
        ValueError: For an empty name (``"paper,"``) or the same map twice.
    """
    names = [name.strip() for name in str(text).split(",")]
    if any(not name for name in names):
        raise ValueError(f"--map {text!r}: an empty map name")
    if len(set(names)) != len(names):
        raise ValueError(f"--map {text!r}: a map named twice")
    return names


def resolve_preset(args):
    """Fill the search settings of ``args`` left at ``None`` from ``args.preset``."""
    preset = presets.PRESETS[getattr(args, "preset", None) or presets.DEFAULT_PRESET]
    for name, value in preset.items():
        if getattr(args, name, None) is None:
            setattr(args, name, value)
    return args


def _config(args):
    resolve_preset(args)
    gp_config = GPConfig(
        set_name=args.set_name,
        fitness=args.fitness,
        battles=args.battles,
        selection=args.selection,
        tournament=args.tournament,
        islands=args.islands,
        migrate_every=args.migrate_every,
        retest=args.retest,
    )
    if getattr(args, "context", None) is None:
        return gp_config
    return CGPConfig(
        gp=gp_config,
        context=args.context,
        genes=args.genes,
        max_genes=args.max_genes,
        gene_start=args.gene_start,
        warm_share=args.warm_share,
        evolve_contexts=args.evolve_contexts,
        specialize_every=args.specialize_every,
        specialize_options=(
            *zip(
                ("fixed_generations", "patience", "max_generations"),
                args.specialize_budget,
                strict=True,
            ),
            ("start", args.specialize_start),
        ),
        refine_every=args.refine_every,
    )


def _meta(args, config):
    extra = {}
    if isinstance(config, CGPConfig):
        extra = {
            "context": config.context,
            "evolve_contexts": config.evolve_contexts,
            "gene_start": config.gene_start,
            "warm_share": config.warm_share,
            "specialize_start": dict(config.specialize_options).get("start"),
        }
    return {
        **extra,
        "set": config.set_name,
        "fitness": config.fitness,
        "map": args.map,
        "seed": args.seed,
        "population": args.population,
        "battles": args.battles,
        "selection": args.selection,
        "tournament": args.tournament,
        "islands": args.islands,
        "migrate_every": args.migrate_every,
        "retest": args.retest,
        "elites": args.elites,
        "rules": DEFAULT_RULES.to_dict(),
    }


STAGE_NAMES = {
    "staged": {1: "find", 2: "find+win", 3: "fight"},
    "staged-wins": {1: "find", 2: "win"},
}
"""Names of the stages of the staged fitnesses, for progress lines."""


def fitness_text(fitness, values):
    """A fitness as a person reads it: ``stage 2 (win) 0.6700``, or its number(s)."""
    stages = STAGE_NAMES.get(fitness)
    if stages and len(values) == 2:
        stage = int(values[0])
        return f"stage {stage} ({stages.get(stage, '?')}) {values[1]:.4g}"
    return ", ".join(f"{v:.4g}" for v in values)


def _left(seconds):
    return f"{seconds / 60:.0f} min" if seconds >= 90 else f"{seconds:.0f} s"


def _progress_line(record, fitness="", generations=None, left=None):
    """One line of a run's progress; ``left``: an estimate of the seconds to go."""
    best = record["best"]
    of = f" of {generations}" if generations else ""
    eta = "" if left is None else f"  ~{_left(left)} left"
    return (
        f"gen {record['gen'] + 1:4d}{of}  best {fitness_text(fitness, best['fitness'])}  "
        f"success {best['success']:6.1%}  perfect {best['perfect']:6.1%}  "
        f"found {best['found']:6.1%}  killed {best['killed']:6.1%}  size {best['size']:4d}  "
        f"{record['seconds']:.1f} s{eta}"
    )


def run(args, out=sys.stdout):
    """Run the GP described by parsed ``args``; return the result dict (also ``test.json``)."""
    config = _config(args)
    check_run_options(args)
    arenas = [get_arena(name) for name in map_names(args.map)]
    arena = arenas[0]  # the map of the final test
    if isinstance(config, CGPConfig):
        toolbox = make_cgp_toolbox(config, arenas, DEFAULT_RULES, args.seed)
        extra_step = cgp_extra_step
    else:
        toolbox = make_toolbox(config, arenas, DEFAULT_RULES, args.seed)
        extra_step = None
    digest = ",".join(folders.map_digest(a.map) for a in arenas)
    meta = {**_meta(args, config), "map_digest": digest}
    if args.resume:
        state, old_meta = load_checkpoint(args.resume, toolbox)
        check_same_run(args.resume, old_meta, meta)
        if args.minutes is None:  # the budget the run started with
            args.minutes = old_meta.get("minutes")
    else:
        state = new_state(toolbox, args.population, args.seed)
    meta["minutes"] = args.minutes  # the whole run's budget, kept for its resumes
    # Only now, with the checkpoint read and checked, is anything written.
    home = os.path.dirname(os.path.abspath(args.resume)) if args.resume else None
    if args.out:
        folder = args.out
    elif home:
        folder = os.path.dirname(args.resume) or "."
    else:
        base = os.path.join("runs", f"{config.set_name}-{config.fitness}-{args.seed}")
        folder = folders.fresh_folder(base)
    resuming = home is not None and os.path.realpath(folder) == os.path.realpath(home)
    lock = folders.claim(folder, resuming, overwrite=getattr(args, "overwrite", False))
    checkpoint = os.path.join(folder, "checkpoint.json")
    map_, workers, close = parallel.make_map(args.workers)
    toolbox.register("map", map_)
    chunks = 1 if workers == 1 else workers * 4
    log_path = os.path.join(folder, "log.jsonl")
    with open(log_path, "w", encoding="utf-8") as log:
        for entry in logbook_entries(state.logbook):
            log.write(dumps(entry) + "\n")
    # --minutes is the whole run's budget: a resumed run has spent state.elapsed of it
    deadline = time.monotonic() + 60 * args.minutes - state.elapsed if args.minutes else None
    pacer = Pacer(getattr(args, "checkpoint_share", 1.0))

    def on_generation(state, entry):
        if not args.quiet:
            # the sooner of what the generations and the minutes leave
            spent = state.elapsed / max(1, state.generation)
            left = [spent * (args.generations - state.generation)]
            if deadline is not None:
                left.append(max(0.0, deadline - time.monotonic()))
            line = _progress_line(entry, config.fitness, args.generations, min(left))
            print(line, file=out, flush=True)
        with open(log_path, "a", encoding="utf-8") as log:
            log.write(dumps(entry) + "\n")
        now = time.monotonic()
        if state.generation % args.checkpoint_every == 0 and pacer.due(now):
            save_checkpoint(checkpoint, state, meta, wait=False)  # written meanwhile
            # its snapshot, and the previous write (finished: save waited for it)
            pacer.spent(now, time.monotonic() - now + last_write_seconds())

    def on_untie(state):
        save_checkpoint(checkpoint, state, meta)
        if not args.quiet:
            print(f"genes untied at generation {state.generation}", file=out, flush=True)

    interrupted = False
    if not args.quiet and state.generation == 0:
        print(
            f"{folder}: population {args.population}, preset {args.preset}"
            f" ({config.fitness}, {getattr(args, 'selection', '')}); the first generation"
            " also compiles the battle engine (numba: up to a minute the first time)",
            file=out,
            flush=True,
        )
    signalled = []
    previous = _note_interrupts(signalled)
    try:
        common = dict(elites=args.elites, chunks=chunks, on_generation=on_generation)
        if not isinstance(config, CGPConfig) or warm_phase(
            state, toolbox, args, deadline, on_untie, **common
        ):
            eaSoldier(
                state, toolbox, args.generations, deadline=deadline, extra_step=extra_step,
                **common,
            )  # fmt: skip
    except KeyboardInterrupt:
        interrupted = True
    except Exception:
        # numpy can turn a KeyboardInterrupt raised inside it into another error
        # (a TypeError): after a Ctrl-C, that error is the Ctrl-C. The state is
        # still the last generation's, as eaSoldier changes it only at the end.
        if not signalled:
            raise
        interrupted = True
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)
        close()
    save_checkpoint(checkpoint, state, meta)
    if interrupted:
        # a Ctrl-C inside on_generation can come between the logbook and its log line
        write_text(log_path, "".join(dumps(e) + "\n" for e in logbook_entries(state.logbook)))
        print(f"interrupted: the run is saved in {checkpoint}; continue with --resume", file=out)
    result = finish(state, toolbox, arena, args, folder, out, interrupted)
    folders.release(lock)
    result["interrupted"] = interrupted
    if not args.quiet and not interrupted and "best_file" in result:
        print(what_next(result, folder), file=out, flush=True)
    return result


def what_next(result, folder):
    """The lines a finished run ends with: where its files are, what to run next."""
    best = result["best_file"]
    lines = [f"done: {result['generations']} generations in {_left(result['elapsed'])}."]
    lines.append(f"  best program: {best}")
    if "test" in result:
        lines.append(f"  its test:     {os.path.join(folder, 'test.json')}")
    lines.append(f"  progress:     {os.path.join(folder, 'progress.png')}")
    lines.append("next:")
    lines.append(f"  soldier-deap test {best} --map bunker     # on another map")
    lines.append(f"  soldier-deap replay {best} --pick first-loss --out loss.gif")
    lines.append(f"  soldier-deap show {best} --listing --battles 2000")
    return "\n".join(lines)


def _note_interrupts(signalled):
    # Chain the current Ctrl-C handler with one that notes it ran; returns the
    # handler to restore (None when signals cannot be set here).
    try:
        current = signal.getsignal(signal.SIGINT)
        if not callable(current):
            return None

        def handler(signum, frame):
            signalled.append(signum)
            current(signum, frame)

        signal.signal(signal.SIGINT, handler)
        return current
    except ValueError:  # not the main thread
        return None


def warm_phase(state, toolbox, args, deadline, on_untie, **options):
    """Evolve a contextual run's warm start while it lasts; return whether the genes are untied.

    The generations run with :func:`.cgp.tied_toolbox` until the plan of
    :func:`warm_start` is spent, then ``state.extra["untied_at"]`` is set and
    ``on_untie(state)`` called. ``False``: the run's own budget ended first.
    ``options`` go to :func:`.algorithms.eaSoldier`.
    """
    if not warm_start(state, toolbox.config, args, deadline):
        return True
    warm, limit, warm_deadline = state.extra["warm"], args.generations, deadline
    if "seconds" in warm:
        ends = time.monotonic() + warm["seconds"] - state.elapsed
        warm_deadline = ends if deadline is None else min(deadline, ends)
    else:
        limit = min(limit, warm["generations"])
    eaSoldier(state, tied_toolbox(toolbox), limit, deadline=warm_deadline, **options)
    # eaSoldier returns early only when its own budget (or the run's) is spent
    if state.generation >= args.generations or (
        deadline is not None and time.monotonic() >= deadline
    ):
        return False
    state.extra["untied_at"] = state.generation
    on_untie(state)
    return True


def warm_start(state, config, args, deadline):
    """Whether a contextual run is (still) in its warm start; plans it on first call.

    The plan, kept in ``state.extra["warm"]``, is ``{"seconds": S}``
    (``warm_share`` of the run's ``--minutes``, its whole budget in every
    session) or ``{"generations": G}``
    (``warm_share`` of ``--generations``, the run's total in every session).
    ``state.extra["untied_at"]`` is the generation the genes untied at.
    """
    if "untied_at" in state.extra:
        return False
    warm = state.extra.get("warm")
    if warm is None and (config.warm_share <= 0 or state.generation > 0):
        state.extra["untied_at"] = state.generation  # no warm start (or a run from before it)
        return False
    if deadline is not None and warm is None:
        state.extra["warm"] = {"seconds": config.warm_share * 60 * args.minutes}
    elif warm is None or "generations" in warm:
        # --generations is the run's total, the same in every session
        state.extra["warm"] = {"generations": round(config.warm_share * args.generations)}
    if warm_over(state):
        state.extra["untied_at"] = state.generation
        return False
    return True


def warm_over(state):
    """Whether the warm start planned in ``state.extra["warm"]`` is spent."""
    warm = state.extra["warm"]
    if "seconds" in warm:
        return state.elapsed >= warm["seconds"]
    return state.generation >= warm["generations"]


def finish(state, toolbox, arena, args, folder, out, interrupted=False):
    """Save the best program, test it, plot the run; return the result dict."""
    result = {"folder": folder, "generations": state.generation, "elapsed": state.elapsed}
    if not len(state.hall_of_fame):
        return result
    best = state.hall_of_fame[0]
    comments = [f"best of {state.generation} generations, seed {args.seed}, map {args.map}"]
    if args.validation_battles:
        candidates = list(state.hall_of_fame)
        index, tallies = choose_champion(candidates, toolbox.spec, args.validation_battles)
        best = candidates[index]
        result["validation"] = {
            "battles": args.validation_battles,
            "chosen": index,
            "success": [t.wins / t.n for t in tallies],
        }
        comments.append(
            f"champion: hall-of-fame member {index + 1} of {len(candidates)}, best on"
            f" {args.validation_battles} validation battles"
        )
    best_path = os.path.join(folder, "best.txt")
    behaviour, selector, text = [best], None, None
    if isinstance(toolbox.config, CGPConfig):
        spec = toolbox.context
        labels = None if spec.has_points else spec.labels(arena)
        text = format_genes(best, toolbox.config.set_name, spec, labels, comments)
        behaviour, selector = [g.tree for g in best], spec.selector(best, arena, DEFAULT_RULES)
    save_behaviour(best_path, best, toolbox.config.set_name, comments, text=text)
    result.update(best=describe(best)[0], best_file=best_path, fitness=list(best.fitness.values))
    if args.test_battles and not interrupted:
        from soldier_deap.engine.play import tally
        from soldier_deap.rng import TEST_FIRST_BATTLE

        started = time.monotonic()
        t = tally(
            behaviour, arena, DEFAULT_RULES, args.test_seed, args.test_battles,
            pset=toolbox.pset, selector=selector, first_battle=TEST_FIRST_BATTLE,
        )  # fmt: skip
        result["test"] = scores.summary(t)
        result["test_seconds"] = time.monotonic() - started
        print(scores.format_rates(t), file=out)
    write_json(os.path.join(folder, "test.json"), result)
    from soldier_deap.review.plots import plot_run

    plot_run(logbook_entries(state.logbook), os.path.join(folder, "progress.png"))
    return result


def main(
    argv=None,
    set_name="stack",
    fitness=None,
    description=None,
    context=None,
    evolve_contexts=False,
):
    """Parse the command line and run; returns an exit status.

    With ``context`` (``rooms``, ``stages``, ``nearest xy``, ``nearest generic``)
    the run is contextual GP, with its options (:func:`add_cgp_arguments`).
    """
    parser = argparse.ArgumentParser(description=description or "Evolve a soldier behaviour.")
    add_run_arguments(parser, set_name, fitness)
    if context is not None:
        add_cgp_arguments(parser, context, evolve_contexts)
    folders.add_folder_arguments(one_line_errors(parser))
    from soldier_deap.cli import report_errors

    def session():
        args = parser.parse_args(argv)
        return 130 if run(args).get("interrupted") else 0

    return report_errors(session, parser.prog)
