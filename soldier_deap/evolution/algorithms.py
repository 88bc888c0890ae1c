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
import random
import time
from dataclasses import dataclass, field

import numpy as np
from deap import tools

from soldier_deap import scores
from soldier_deap.evolution.evaluate import evaluate_population
from soldier_deap.genes import Gene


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
    """Return an empty ``Logbook`` with the columns the loop records."""
    logbook = tools.Logbook()
    logbook.header = ["gen", "nevals", "fitness", "size", "best", "seconds"]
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
    if isinstance(individual, list) and individual and isinstance(individual[0], Gene):
        text = " | ".join(f"{gene.point} {gene.tree}" for gene in individual)
        return text, sum(len(gene.tree) for gene in individual)
    return str(individual), len(individual)


def best_rates(individual):
    """Return the four rates (and fitness) of an evaluated individual, JSON-ready."""
    r = scores.rates(individual.tally)
    text, size = describe(individual)
    return {
        "perfect": r["perfect"]["rate"],
        "success": r["success"]["rate"],
        "found": r["found"]["rate"],
        "killed": r["killed"]["rate"],
        "fitness": list(individual.fitness.values),
        "size": size,
        "program": text,
    }


def vary(population, toolbox, n, cxpb, mutpb):
    """Return ``n`` new individuals bred from ``population`` by tournament selection.

    Each is, with probability ``cxpb``, a child of subtree crossover of two
    selected parents; with ``mutpb`` a mutated selected parent; else a copy of
    a selected parent (reproduction). Draws from the global ``random``.
    """
    offspring = []
    while len(offspring) < n:
        op = random.random()
        if op < cxpb:
            a, b = (toolbox.clone(p) for p in toolbox.select(population, 2))
            a, b = toolbox.mate(a, b)
            offspring.extend([a, b][: n - len(offspring)])
        elif op < cxpb + mutpb:
            (child,) = toolbox.mutate(toolbox.clone(toolbox.select(population, 1)[0]))
            offspring.append(child)
        else:
            offspring.append(toolbox.clone(toolbox.select(population, 1)[0]))
    for child in offspring:
        del child.fitness.values
        child.tally = None
    return offspring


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
    ``time.monotonic()`` value after which no new generation starts;
    ``on_generation(state, entry)`` is called after each generation with the
    state ready to be checkpointed (the next population, not yet evaluated)
    and the generation's log entry as a plain dict. ``extra_step(population,
    toolbox, generation)`` (contextual GP's specialization or refinement) may
    return new individuals, which take the place of as many offspring; it runs
    with the run's random state, after variation.
    """
    stats = stats or statistics()
    config = toolbox.config
    while state.generation < generations:
        started = time.monotonic()
        # ``state`` changes only at the end of the generation, so a Ctrl-C anywhere
        # leaves it as the last checkpoint holds it. (The population's fitnesses are
        # set in place, but every generation evaluates every individual afresh.)
        population = state.population
        nevals = evaluate_population(
            population, toolbox.spec, state.generation, toolbox.map, chunks
        )
        hall_of_fame = copy.deepcopy(state.hall_of_fame)
        hall_of_fame.update(population)
        best = max(population, key=lambda ind: ind.fitness)
        record = stats.compile(population)
        keep = min(elites, len(hall_of_fame), len(population) - 1)
        saved = random.getstate()
        random.setstate(state.random_state)
        try:
            offspring = vary(population, toolbox, len(population) - keep, config.cxpb, config.mutpb)
            if extra_step is not None:
                newcomers = extra_step(population, toolbox, state.generation)
                offspring[: len(newcomers)] = newcomers
            random_state = random.getstate()
        finally:
            random.setstate(saved)
        for elite in hall_of_fame[:keep]:
            child = toolbox.clone(elite)
            del child.fitness.values
            child.tally = None
            offspring.append(child)
        seconds = time.monotonic() - started
        entry = dict(
            gen=state.generation, nevals=nevals, best=best_rates(best), seconds=seconds, **record
        )
        state.population, state.hall_of_fame, state.random_state = (
            offspring,
            hall_of_fame,
            random_state,
        )
        state.logbook.record(**entry)
        state.generation += 1
        state.elapsed += seconds
        if on_generation is not None:
            on_generation(state, logbook_entry(state.logbook, -1))
        if deadline is not None and time.monotonic() >= deadline:
            break
    return state
