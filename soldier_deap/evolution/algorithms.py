"""The generational loop: evaluate, keep the best, select, vary (the paper's GP).

State is explicit: a :class:`RunState` goes in and comes out, holding the
population about to be evaluated, the generation number, the hall of fame, the
logbook and the random state. DEAP's operators draw from the global ``random``
module, so the loop loads ``state.random_state`` into it before varying and
saves it after: a run is fixed by its seed, and a run stopped after any
generation and resumed from its :mod:`checkpoint <.checkpoint>` continues
exactly as if it had not stopped.
"""

import copy
import functools
import random
import time
from dataclasses import dataclass, field, replace

import numpy as np
from deap import tools

from soldier_deap import scores
from soldier_deap.evolution import curriculum, polish, selection
from soldier_deap.evolution.evaluate import evaluate_population, map_shares, tallies_of
from soldier_deap.genes import Gene
from soldier_deap.programs.parse import parse_program


@dataclass
class RunState:
    """Everything a run needs to go on: what a checkpoint holds."""

    generation: int  # the generation the population is about to be evaluated in
    population: list
    hall_of_fame: tools.HallOfFame
    logbook: tools.Logbook
    random_state: tuple  # random.getstate() of the run's own generator
    elapsed: float = 0.0  # seconds spent in earlier sessions of the run
    extra: dict = field(default_factory=dict)


def new_state(toolbox, population_size, seed, hall_of_fame_size=10):
    """Return the state of a new run: a random population of ``population_size``."""
    if population_size < 2:
        raise ValueError(f"population size must be >= 2, got {population_size}")
    rng = random.Random(seed)
    saved = random.getstate()
    random.setstate(rng.getstate())
    try:
        population = toolbox.population(n=population_size)
        random_state = random.getstate()
    finally:
        random.setstate(saved)
    return RunState(0, population, tools.HallOfFame(hall_of_fame_size), new_logbook(), random_state)


def new_logbook():
    """Return an empty ``Logbook`` with the columns the loop records.

    ``print(logbook)`` shows a few columns a chapter (the best program's text
    stays in its records, ``logbook.chapters["best"][i]["program"]``, but is
    not printed: it made every row hundreds of characters wide).
    """
    logbook = tools.Logbook()
    logbook.header = ["gen", "nevals", "fitness", "size", "best", "seconds"]
    logbook.chapters["fitness"].header = ["avg", "max"]
    logbook.chapters["size"].header = ["avg", "max"]
    logbook.chapters["best"].header = ["success", "found", "killed", "size"]
    return logbook


def logbook_entry(logbook, i):
    """Return entry ``i`` of a DEAP ``Logbook`` as a plain dict, its chapters merged in."""
    merged = dict(logbook[i])
    for name, chapter in logbook.chapters.items():
        merged[name] = dict(chapter[i])
    return merged


def logbook_entries(logbook):
    """Return all of a DEAP ``Logbook``'s entries as plain dicts (see :func:`logbook_entry`)."""
    return [logbook_entry(logbook, i) for i in range(len(logbook))]


def statistics():
    """Return the ``tools.MultiStatistics`` of fitness (per value) and size."""

    def fitness(ind):
        return ind.fitness.values

    stats = tools.MultiStatistics(fitness=tools.Statistics(fitness), size=tools.Statistics(len))
    stats.register("avg", lambda v: np.mean(v, axis=0).tolist())
    stats.register("max", lambda v: np.max(v, axis=0).tolist())
    stats.register("min", lambda v: np.min(v, axis=0).tolist())
    return stats


def describe(individual):
    """``(text, size)`` of an individual: its line and node count, or its genes' (GP or CGP)."""
    if _is_contextual(individual):
        text = " | ".join(f"{gene.point} {gene.tree}" for gene in individual)
        return text, sum(len(gene.tree) for gene in individual)
    return str(individual), len(individual)


def best_rates(individual):
    """Return the four rates (and fitness) of an evaluated individual, JSON-ready."""
    r = scores.rates(individual.tally)
    text, size = describe(individual)
    out = {
        "perfect": r["perfect"]["rate"],
        "success": r["success"]["rate"],
        "found": r["found"]["rate"],
        "killed": r["killed"]["rate"],
        "fitness": list(individual.fitness.values),
        "size": size,
        "program": text,
    }
    if _is_contextual(individual):
        out["genes"] = len(individual)  # "size" counts the nodes of all of them
    return out


def _is_contextual(individual):
    return isinstance(individual, list) and bool(individual) and isinstance(individual[0], Gene)


def invalidate(individual):
    """Forget ``individual``'s fitness and tally: it is evaluated again, on new battles."""
    del individual.fitness.values
    individual.tally = None


def vary(population, toolbox, n, cxpb, mutpb, invalidate=invalidate):
    """Return ``n`` new individuals bred from ``population`` with ``toolbox.select``.

    Each is, with probability ``cxpb``, a child of ``toolbox.mate`` on two
    selected parents; with ``mutpb`` a selected parent changed by
    ``toolbox.mutate``; else a copy of a selected parent (reproduction), as
    DEAP's ``varOr`` but one child at a time. Parents are copied by
    ``toolbox.clone`` first; every new individual then goes through
    ``invalidate``. The main loop, islands and contextual specialization
    all breed with it. Draws from the global ``random``.
    """
    select = _selector(toolbox, population)
    offspring = []
    while len(offspring) < n:
        op = random.random()
        if op < cxpb:
            a, b = (toolbox.clone(p) for p in select(2))
            a, b = toolbox.mate(a, b)
            offspring.extend([a, b][: n - len(offspring)])
        elif op < cxpb + mutpb:
            (child,) = toolbox.mutate(toolbox.clone(select(1)[0]))
            offspring.append(child)
        else:
            offspring.append(toolbox.clone(select(1)[0]))
    for child in offspring:
        invalidate(child)
    return offspring


def _selector(toolbox, population):
    # ``k -> toolbox.select(population, k)``; for lexicase one picker for the whole
    # breeding, with the same draws (``selection.lexicase_picker``)
    select = toolbox.select
    lexicase = getattr(select, "func", None) is selection.selLexicase and not select.args
    if lexicase and population:
        return selection.lexicase_picker(population, **select.keywords)
    return functools.partial(select, population)


def demes(size, islands):
    """Split ``range(size)`` into ``islands`` contiguous ``range`` s of near-equal size."""
    shares = map_shares(size, max(1, min(islands, size)))
    return [range(offset, offset + count) for offset, count in shares]


def vary_islands(population, toolbox, n, cxpb, mutpb, islands, migrate):
    """Return ``n`` new individuals, each island (deme) bred from its own members.

    The population is cut into ``islands`` contiguous demes (:func:`demes`);
    each breeds as many offspring as it has members by :func:`vary` (the last
    deme ``len(population) - n`` fewer: the elites take their places), so the
    demes keep their places in the next population. With ``migrate``, each
    deme's best individual is copied into a random place of the next deme's
    offspring (a ring, as DEAP's ``migRing``). Draws from the global ``random``.
    """
    parts = demes(len(population), islands)
    offspring = []
    for d, deme in enumerate(parts):
        count = len(deme) - (len(population) - n if d == len(parts) - 1 else 0)
        kids = vary([population[i] for i in deme], toolbox, count, cxpb, mutpb)
        if migrate and kids:
            source = parts[(d - 1) % len(parts)]
            migrant = toolbox.clone(max((population[i] for i in source), key=_fitness))
            del migrant.fitness.values
            migrant.tally = None
            kids[random.randrange(len(kids))] = migrant
        offspring.extend(kids)
    return offspring


def _fitness(ind):
    return ind.fitness


def retest(population, toolbox, generation, top, battles, spec=None):
    """Play the ``top`` best of ``population`` on ``battles`` more battles; return them.

    Their fitness becomes that of their generation's battles and the extra
    ones together (their tallies added), so the hall of fame, the elites and
    the champion are chosen on ``spec.battles + battles`` battles instead of
    the few every individual plays. The extra battles of generation ``g`` are
    indices ``RETEST_FIRST_BATTLE + g * battles ..``, neither training,
    validation nor test battles. Ties keep the population's order. ``spec``
    (default ``toolbox.spec``) is the generation's (:mod:`.curriculum`).
    """
    spec = toolbox.spec if spec is None else spec
    order = sorted(range(len(population)), key=lambda i: population[i].fitness, reverse=True)
    chosen = [population[i] for i in order[:top]]
    extra = tallies_of(
        chosen,
        replace(spec, battles=battles, cases=False),
        generation,
        first_battle=RETEST_FIRST_BATTLE + generation * battles,
    )
    values = scores.get_fitness(spec.fitness).values
    for ind, tally in zip(chosen, extra, strict=True):
        ind.tally = ind.tally + tally
        ind.fitness.values = values(ind.tally)
    return chosen


RETEST_FIRST_BATTLE = 1 << 38
"""The first battle index of :func:`retest` (below validation, far above training)."""


def polished_individual(text, toolbox):
    """The program a polish ended with (its text, parsed without ``eval``) as a new individual."""
    child = toolbox.individual_from(parse_program(text, toolbox.pset, toolbox.pset.rules))
    child.tally = None
    return child


SETTLED_KEPT = 20
"""How many programs whose edits lost a race a run remembers (not raced again)."""


def polish_step(population, toolbox, generation, extra, chunks=1):
    """Polish the best program of an evaluated ``population``; ``(new extra, Polished)``.

    ``extra`` is the run's ``state.extra``: its ``"polished"`` is the text of
    the last polish's program, ``"settled"`` the texts of the programs whose
    edits lost a race (:func:`soldier_deap.evolution.polish.polish`). The new
    extra holds the program the polish keeps and the settled list updated;
    ``extra`` itself is not changed.
    """
    config = toolbox.config
    known = extra.get("polished")
    known = None if known is None else polished_individual(known, toolbox)
    settled = list(extra.get("settled") or ())
    best = max(population, key=_fitness)
    tree, report = polish.polish(
        best, known, toolbox.spec, toolbox.pset, generation,
        toolbox.pset.rules, toolbox.map, chunks, polish.race_stages(config.polish_battles),
        config.polish_sizes, settled,
    )  # fmt: skip
    if report.parent is not None and report.leaf is None:
        settled = (settled + [str((best, known)[report.parent])])[-SETTLED_KEPT:]
    return {**extra, "polished": str(tree), "settled": settled}, report


def eaSoldier(  # noqa: N802 - DEAP's naming of algorithms
    state,
    toolbox,
    generations,
    *,
    elites=1,
    stats=None,
    chunks=1,
    deadline=None,
    on_generation=None,
    extra_step=None,
):
    """Run generations until ``generations`` have been evaluated (or ``deadline``).

    ``state`` is a :class:`RunState` (changed in place and returned);
    ``toolbox`` a :func:`~soldier_deap.evolution.toolbox.make_toolbox` toolbox
    whose ``map`` distributes evaluation in ``chunks`` pieces; ``elites`` best
    of the hall of fame join each new population; ``deadline`` a
    ``time.monotonic()`` value after which no new generation starts, or a
    function of the state that returns one (asked after each generation);
    ``on_generation(state, entry)`` is called after each generation with the
    state ready to be checkpointed (the next population, not yet evaluated)
    and the generation's log entry as a plain dict. ``extra_step(population,
    toolbox, generation)`` (contextual GP's specialization or refinement) may
    return new individuals, which take the place of as many offspring; it runs
    with the run's random state, after variation. With ``config.polish`` =
    ``G``, every ``G`` th generation's best program is polished
    (:func:`polish_step`) and the program it ends with takes the first offspring's
    place in every later population; the log entry of a polish has a
    ``polish`` line (a string: the ``Logbook`` would make a dict a chapter).
    With ``config.curriculum`` = ``G``, generations before ``G`` train on the
    rules :func:`.curriculum.spec_at` gives (polishing keeps the run's rules).
    """
    stats = stats or statistics()
    config = toolbox.config
    while state.generation < generations:
        started = time.monotonic()
        # ``state`` changes only at the end of the generation, so a Ctrl-C anywhere
        # leaves it as the last checkpoint holds it. (The population's fitnesses are
        # set in place, but every generation evaluates every individual afresh.)
        population = state.population
        spec = curriculum.spec_at(toolbox.spec, config, state.generation)
        nevals = evaluate_population(population, spec, state.generation, toolbox.map, chunks)
        if config.retest:
            retest(population, toolbox, state.generation, config.retest_top, config.retest, spec)
        hall_of_fame = copy.deepcopy(state.hall_of_fame)
        hall_of_fame.update(population)
        best = max(population, key=lambda ind: ind.fitness)
        record = stats.compile(population)
        keep = min(elites, len(hall_of_fame), len(population) - 1)
        saved = random.getstate()
        random.setstate(state.random_state)
        try:
            n = len(population) - keep
            if config.islands > 1:
                every = config.migrate_every
                migrate = state.generation > 0 and state.generation % every == 0
                offspring = vary_islands(
                    population, toolbox, n, config.cxpb, config.mutpb, config.islands, migrate
                )
            else:
                offspring = vary(population, toolbox, n, config.cxpb, config.mutpb)
            if extra_step is not None:
                newcomers = extra_step(population, toolbox, state.generation)
                offspring[: len(newcomers)] = newcomers
            random_state = random.getstate()
        finally:
            random.setstate(saved)
        extra, report = state.extra, None
        if config.polish and (state.generation + 1) % config.polish == 0:
            extra, report = polish_step(population, toolbox, state.generation, extra, chunks)
        if config.polish and "polished" in extra:
            offspring[0] = polished_individual(extra["polished"], toolbox)
        for elite in hall_of_fame[:keep]:
            child = toolbox.clone(elite)
            del child.fitness.values
            child.tally = None
            offspring.append(child)
        seconds = time.monotonic() - started
        entry = dict(
            gen=state.generation, nevals=nevals, best=best_rates(best), seconds=seconds, **record
        )
        if report is not None:
            entry["polish"] = report.text()
        state.population, state.hall_of_fame, state.random_state = (
            offspring,
            hall_of_fame,
            random_state,
        )
        state.extra = extra
        state.logbook.record(**entry)
        state.generation += 1
        state.elapsed += seconds
        if on_generation is not None:
            on_generation(state, logbook_entry(state.logbook, -1))
        if deadline is not None:
            ends = deadline(state) if callable(deadline) else deadline
            if time.monotonic() >= ends:
                break
    return state
