"""A whole GP run from the command line: evolve, checkpoint, test the best, plot.

Used by ``soldier-deap evolve`` and the scripts in ``experiments/``. A run
writes into its ``--out`` folder: ``checkpoint.json`` (every K generations and
on Ctrl-C), ``log.jsonl`` (one line per generation), ``best.txt`` (the best
program, a behaviour file), ``test.json`` (its test of 400,000 battles on
battle indices no run trains on) and ``progress.png`` (fitness and the four
rates over generations).
"""

import dataclasses
import functools
import os
import signal
import sys
import time
from collections.abc import Mapping

from soldier_deap import scores
from soldier_deap.arena import get_arena
from soldier_deap.argtypes import (
    check_run_options,
    one_line_errors,
)
from soldier_deap.atomic import dumps, write_json, write_text
from soldier_deap.evolution import champion as choice
from soldier_deap.evolution import folders, parallel
from soldier_deap.evolution.algorithms import describe, eaSoldier, new_state, polished_individual
from soldier_deap.evolution.cgp import CGPConfig, cgp_extra_step, make_cgp_toolbox
from soldier_deap.evolution.cgp_warm import warm_phase
from soldier_deap.evolution.checkpoint import (
    CheckpointError,
    Pacer,
    check_same_run,
    last_write_seconds,
    load_checkpoint,
    logbook_entries,
    read_checkpoint,
    save_checkpoint,
)
from soldier_deap.evolution.options import (
    adopt_checkpoint_settings,
    map_names,
    run_config,
    run_meta,
    technique_parser,
)
from soldier_deap.evolution.progress import progress_line, what_next
from soldier_deap.evolution.settings import RunSettings
from soldier_deap.evolution.toolbox import make_toolbox
from soldier_deap.programs.files import format_genes, save_behaviour
from soldier_deap.rules import DEFAULT_RULES
from soldier_deap.scores import get_fitness


@dataclasses.dataclass
class RunResult(Mapping):
    """What a run returns: where its files are, its best program and that program's test.

    :meth:`to_dict` is ``test.json``. It reads as that dict too (with
    ``interrupted``), so ``result["test"]["success"]["rate"]`` and
    ``result.get("interrupted")`` work as on the dict that runs returned before.
    """

    folder: str
    """The run folder."""
    generations: int
    """Generations evolved (a resumed run's included)."""
    elapsed: float
    """Seconds of evolution (a resumed run's included)."""
    validation: dict | None = None
    """How the champion was chosen on validation battles (None: the hall of fame's top)."""
    best: str | None = None
    """The champion's program (None: no generation was evaluated)."""
    best_file: str | None = None
    """Its behaviour file, ``best.txt``."""
    fitness: list | None = None
    """Its fitness values."""
    test: dict | None = None
    """Its final test (:func:`soldier_deap.scores.summary`; None: no test)."""
    test_seconds: float | None = None
    """How long the test took."""
    interrupted: bool = False
    """Whether a Ctrl-C stopped the run (its checkpoint is kept: resume it)."""

    def to_dict(self):
        """The content of ``test.json``: the fields that are set, but ``interrupted``."""
        values = ((f.name, getattr(self, f.name)) for f in dataclasses.fields(self))
        return {k: v for k, v in values if v is not None and k != "interrupted"}

    def _mapping(self):
        return {**self.to_dict(), "interrupted": self.interrupted}

    def __getitem__(self, key):
        return self._mapping()[key]

    def __iter__(self):
        return iter(self._mapping())

    def __len__(self):
        return len(self._mapping())


def as_settings(settings):
    """A copy of ``settings`` (:class:`RunSettings`, or parsed ``argparse`` options) to run.

    A namespace's attributes that are not settings (a command's own) are left.
    """
    if isinstance(settings, RunSettings):
        return dataclasses.replace(settings)
    return RunSettings.from_namespace(settings)


def resumed_settings(settings, data, out=None):
    """Return ``settings`` with what the checkpoint ``data`` holds filled in where left ``None``.

    ``data`` is :func:`.checkpoint.read_checkpoint`'s dict of ``settings.resume``.
    The values taken are checked as the command line checks them
    (:class:`.checkpoint.CheckpointError` naming the file); a line to ``out``
    names them.
    """
    filled = adopt_checkpoint_settings(settings, data.get("meta"))
    try:
        settings = dataclasses.replace(settings)  # checks every field again
    except ValueError as error:
        raise CheckpointError(f"{settings.resume}: its settings are not valid ({error})") from None
    if filled and out is not None and not settings.quiet:
        given = ", ".join(f"{key} {value}" for key, value in filled.items())
        print(f"{settings.resume}: resuming with the run's own {given}", file=out, flush=True)
    return settings


def run(settings, out=sys.stdout):
    """Run the GP that ``settings`` describe; return its :class:`RunResult` (``test.json``).

    ``settings`` is a :class:`RunSettings` (or the parsed options of a run's
    command line); the run works on a copy, and leaves it as it was.
    """
    settings = as_settings(settings)  # its own copy: resolve_preset and a resume fill it
    data = read_checkpoint(settings.resume) if settings.resume else None
    if data is not None:
        settings = resumed_settings(settings, data, out)
    capped = settings.settle_budget()  # with --minutes alone, the minutes are the budget
    config = run_config(settings)
    check_run_options(settings)
    arenas = [get_arena(name) for name in map_names(settings.map)]
    arena = arenas[0]  # the map of the final test
    if isinstance(config, CGPConfig):
        toolbox = make_cgp_toolbox(config, arenas, DEFAULT_RULES, settings.seed)
        extra_step = functools.partial(cgp_extra_step, out=None if settings.quiet else out)
    else:
        toolbox = make_toolbox(config, arenas, DEFAULT_RULES, settings.seed)
        extra_step = None
    digest = ",".join(folders.map_digest(a.map) for a in arenas)
    meta = {**run_meta(settings, config), "map_digest": digest}
    if settings.resume:
        state, old_meta = load_checkpoint(settings.resume, toolbox, data)
        check_same_run(settings.resume, old_meta, meta)
        if settings.minutes is None:  # the budget the run started with
            settings.minutes = old_meta.get("minutes")
    else:
        state = new_state(toolbox, settings.population, settings.seed)
    meta["minutes"] = settings.minutes  # the whole run's budget, kept for its resumes
    # Only now, with the checkpoint read and checked, is anything written.
    home = os.path.dirname(os.path.abspath(settings.resume)) if settings.resume else None
    if settings.out:
        folder = settings.out
    elif home:
        folder = os.path.dirname(settings.resume) or "."
    else:
        base = os.path.join("runs", f"{config.set_name}-{config.fitness}-{settings.seed}")
        folder = folders.fresh_folder(base)
    resuming = home is not None and os.path.realpath(folder) == os.path.realpath(home)
    lock = folders.claim(folder, resuming, overwrite=settings.overwrite)
    checkpoint = os.path.join(folder, "checkpoint.json")
    map_, workers, close = parallel.make_map(settings.workers)
    toolbox.register("map", map_)
    chunks = parallel.chunks_for(workers)
    log_path = os.path.join(folder, "log.jsonl")
    with open(log_path, "w", encoding="utf-8") as log:
        for entry in logbook_entries(state.logbook):
            log.write(dumps(entry) + "\n")
    # --minutes is the whole run's budget: a resumed run has spent state.elapsed of it
    minutes = settings.minutes
    deadline = time.monotonic() + 60 * minutes - state.elapsed if minutes else None
    pacer = Pacer(settings.checkpoint_share)

    def generations_end(state):
        # the budget's end, less what the champion's choice will take after the generations
        seconds = state.logbook[-1]["seconds"] if len(state.logbook) else 0.0
        return deadline - choice.choice_seconds(settings, seconds, state.hall_of_fame.maxsize)

    def on_generation(state, entry):
        if not settings.quiet:
            # the sooner of what the generations and the minutes leave
            spent = state.elapsed / max(1, state.generation)
            left = [spent * (settings.generations - state.generation)] if capped else []
            if deadline is not None:
                left.append(max(0.0, generations_end(state) - time.monotonic()))
            most = settings.generations if capped else None
            line = progress_line(entry, config.fitness, most, min(left))
            print(line, file=out, flush=True)
        with open(log_path, "a", encoding="utf-8") as log:
            log.write(dumps(entry) + "\n")
        now = time.monotonic()
        if state.generation % settings.checkpoint_every == 0 and pacer.due(now):
            save_checkpoint(checkpoint, state, meta, wait=False)  # written meanwhile
            # its snapshot, and the previous write (finished: save waited for it)
            pacer.spent(now, time.monotonic() - now + last_write_seconds())

    def on_untie(state):
        save_checkpoint(checkpoint, state, meta)
        if not settings.quiet:
            print(f"genes untied at generation {state.generation}", file=out, flush=True)

    interrupted = False
    if not settings.quiet and state.generation == 0:
        print(
            f"{folder}: the {config.set_name} set, population {settings.population},"
            f" preset {settings.preset}"
            f" ({config.fitness}, {settings.selection}); the first generation"
            " also compiles the battle engine (numba: up to a minute the first time)",
            file=out,
            flush=True,
        )
    signalled = []
    previous = _note_interrupts(signalled)
    try:
        common = dict(elites=settings.elites, chunks=chunks, on_generation=on_generation)
        if not isinstance(config, CGPConfig) or warm_phase(
            state, toolbox, settings.generations, settings.minutes, deadline, on_untie, **common
        ):
            eaSoldier(
                state, toolbox, settings.generations, extra_step=extra_step,
                deadline=None if deadline is None else generations_end,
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
    result = RunResult(**finish(state, toolbox, arena, settings, folder, out, interrupted))
    folders.release(lock)
    result.interrupted = interrupted
    if not settings.quiet and not interrupted and result.best_file is not None:
        print(what_next(result, folder), file=out, flush=True)
    return result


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


def _choose(state, toolbox, settings, result, comments):
    """The run's champion (:mod:`.champion`); records how it was chosen in ``result``."""
    started = time.monotonic()
    extra = []
    polished = state.extra.get("polished")
    if polished is not None:
        extra.append(polished_individual(polished, toolbox))  # the last polish's
    from_population = settings.champion == "population"
    pool = choice.champion_pool(
        state.hall_of_fame, state.population if from_population else (), extra
    )
    by, spec = settings.champion_by, toolbox.spec
    finalists = list(range(len(pool)))
    if from_population:
        finalists = choice.screen_candidates(
            pool, spec, settings.screen_battles, settings.finalists, by
        )
    index, tallies = choice.choose_champion(
        [pool[i] for i in finalists], spec, settings.validation_battles, by
    )
    chosen = finalists[index]
    best = pool[chosen]
    if not best.fitness.valid:  # the polished program: its validation fitness
        best.fitness.values = get_fitness(toolbox.config.fitness).values(tallies[index])
    label = f"{spec.fitness} fitness" if by == "fitness" else "success"
    result["validation"] = {
        "battles": settings.validation_battles,
        "by": label,
        "pool": settings.champion,
        "candidates": len(pool),
        "screen_battles": settings.screen_battles if from_population else 0,
        "chosen": index,
        "success": [t.wins / t.n for t in tallies],
        "seconds": time.monotonic() - started,
    }
    size = len(state.hall_of_fame)
    if chosen < size:
        where = f"hall-of-fame member {chosen + 1} of {size}"
    elif chosen < size + len(extra):
        where = "the last polish's program"
    else:
        where = "a member of the last population"
    among = (
        f"best of {len(finalists)} finalists (of {len(pool)} distinct programs of the hall of"
        f" fame and the last population, {settings.screen_battles} battles each)"
        if from_population
        else f"best of {len(pool)}"
    )
    not_success = " (not success)" if by == "fitness" else ""
    comments.append(
        f"champion: {where}, {among} by {label}{not_success}"
        f" on {settings.validation_battles} validation battles"
    )
    return best


def finish(state, toolbox, arena, settings, folder, out, interrupted=False):
    """Save the best program, test it, plot the run; return the dict of ``test.json``."""
    result = {"folder": folder, "generations": state.generation, "elapsed": state.elapsed}
    if not len(state.hall_of_fame):
        return result
    best = state.hall_of_fame[0]
    comments = [f"best of {state.generation} generations, seed {settings.seed}, map {settings.map}"]
    if settings.validation_battles:
        best = _choose(state, toolbox, settings, result, comments)
    best_path = os.path.join(folder, "best.txt")
    behaviour, selector, text = [best], None, None
    if isinstance(toolbox.config, CGPConfig):
        spec = toolbox.context
        labels = None if spec.has_points else spec.labels(arena)
        text = format_genes(best, toolbox.config.set_name, spec, labels, comments)
        behaviour, selector = [g.tree for g in best], spec.selector(best, arena, DEFAULT_RULES)
    save_behaviour(best_path, best, toolbox.config.set_name, comments, text=text)
    result.update(best=describe(best)[0], best_file=best_path, fitness=list(best.fitness.values))
    if settings.test_battles and not interrupted:
        from soldier_deap.engine.play import tally
        from soldier_deap.rng import TEST_FIRST_BATTLE

        started = time.monotonic()
        t = tally(
            behaviour, arena, DEFAULT_RULES, settings.test_seed, settings.test_battles,
            pset=toolbox.pset, selector=selector, first_battle=TEST_FIRST_BATTLE,
        )  # fmt: skip
        result["test"] = scores.summary(t)
        result["test_seconds"] = time.monotonic() - started
        print(scores.format_rates(t), file=out)
    write_json(os.path.join(folder, "test.json"), result)
    from soldier_deap.review.plots import plot_run

    plot_run(logbook_entries(state.logbook), os.path.join(folder, "progress.png"))
    return result


def main(argv=None, technique="stack", description=None):
    """Parse the command line of technique ``technique``'s script and run; returns an exit status.

    ``technique`` names an entry of :data:`~.techniques.TECHNIQUES`: its set,
    and for contextual GP its context kind (:func:`.options.technique_parser`).
    """
    parser = technique_parser(technique, description)
    folders.add_folder_arguments(one_line_errors(parser))
    from soldier_deap.errors import report_errors

    def session():
        args = parser.parse_args(argv)
        return 130 if run(args).interrupted else 0

    return report_errors(session, parser.prog)
