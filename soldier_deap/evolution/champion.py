"""The champion's choice: which of a run's programs it hands over as its result.

Every fitness a run sees is measured on one generation's few battles, so the hall
of fame, the best fitnesses ever seen, holds partly lucky programs, often close
copies of one lineage. The last population is another pool: it has been selected
for a thousand generations more than most of the hall of fame, and lexicase
keeps it varied. Issue 13's probe (``docs/quality.md``, session 17) found the
best of it up to six points above the hall of fame's.

A choice takes a pool of distinct candidates (:func:`champion_pool`), optionally
screens it on a few battles each (:func:`screen_candidates`), and plays the
finalists on more battles (:func:`choose_champion`). Screening and validation
play battle indices that are neither training, retest, polish nor test battles,
and different from each other, so a finalist's lucky screen does not carry into
the final comparison. Everything is a function of the run's final state and
seed: a run, resumed or not, with or without SCOOP, chooses the same champion.
"""

from dataclasses import replace

from soldier_deap import scores
from soldier_deap.evolution.algorithms import describe
from soldier_deap.evolution.evaluate import tallies_of
from soldier_deap.rng import VALIDATION_FIRST_BATTLE

POOLS = ("hall-of-fame", "population")
"""Where the candidates come from: the hall of fame alone, or it and the last population."""

CRITERIA = ("fitness", "success")
"""What the candidates are compared by: the run's fitness, or the share of battles won."""

SCREEN_FIRST_BATTLE = VALIDATION_FIRST_BATTLE + (1 << 38)
"""First battle index of the screening: above the validation battles, below the test's."""


def choice_seconds(settings, generation_seconds, hall_of_fame):
    """An estimate of the seconds a choice will take, at the pace of a generation.

    A timed run (``--minutes``) stops its generations this long before its
    budget ends, so the choice, and not only the evolution, fits in it.

    Args:
        settings: The run's resolved :class:`~.settings.RunSettings`.
        generation_seconds: The last generation's seconds (its battles, lowering
            and variation: more than its battles alone, so the estimate errs long).
        hall_of_fame: The most individuals the run's hall of fame keeps.

    Returns:
        Seconds (float): the choice's battles over a generation's, times
        ``generation_seconds``; 0 without validation battles.
    """
    if not settings.validation_battles:
        return 0.0
    pool = hall_of_fame
    battles = pool * settings.validation_battles
    if settings.champion == "population":
        pool += settings.population
        battles = pool * settings.screen_battles
        battles += min(pool, settings.finalists) * settings.validation_battles
    return generation_seconds * battles / (settings.population * settings.battles)


def champion_pool(hall_of_fame, population=(), extra=()):
    """The distinct candidates of a choice, in a fixed order.

    Args:
        hall_of_fame: Evaluated individuals, best first (a DEAP ``HallOfFame``).
        population: The last population (empty: the hall of fame alone).
        extra: Further individuals (the last polish's program).

    Returns:
        A list of individuals: the hall of fame's, then ``extra``, then the
        population's, each program once (by its text), first appearance kept.
    """
    seen, pool = set(), []
    for individual in (*hall_of_fame, *extra, *population):
        text = describe(individual)[0]
        if text not in seen:
            seen.add(text)
            pool.append(individual)
    return pool


def ranking(by, fitness):
    """The sort key of a choice: a function of a :class:`~soldier_deap.scores.Tally`.

    Args:
        by: A name of :data:`CRITERIA`: ``"fitness"`` ranks by the values of the
            fitness named ``fitness`` (all of ours are maximized), ``"success"``
            by the share of battles won, then by the fitness.
        fitness: A name of :data:`soldier_deap.scores.FITNESSES`.

    Raises:
        ValueError: For an unknown criterion or fitness.
    """
    if by not in CRITERIA:
        raise ValueError(f"unknown champion criterion {by!r}; known: {', '.join(CRITERIA)}")
    values = scores.get_fitness(fitness).values
    if by == "fitness":
        return values
    return lambda t: (t.wins / t.n, values(t))


def screen_candidates(candidates, spec, battles, keep, by="fitness"):
    """The indices of the ``keep`` candidates best on ``battles`` screening battles each.

    Args:
        candidates: Individuals (trees, or gene lists with ``spec.context``).
        spec: The run's :class:`~.evaluate.EvalSpec`.
        battles: Screening battles a candidate (>= 1), from :data:`SCREEN_FIRST_BATTLE`.
        keep: How many to keep (>= 1).
        by: A name of :data:`CRITERIA`.

    Returns:
        A list of candidate indices, best first (ties: the one listed first).
    """
    if battles < 1 or keep < 1:
        raise ValueError(f"need battles >= 1 and keep >= 1, got {battles}, {keep}")
    if len(candidates) <= keep:
        return list(range(len(candidates)))
    return _ranked(candidates, spec, battles, SCREEN_FIRST_BATTLE, by)[0][:keep]


def choose_champion(candidates, spec, battles, by="fitness"):
    """Return ``(index, tallies)``: the candidate best on ``battles`` validation battles.

    Args:
        candidates: Individuals (trees, or gene lists with ``spec.context``).
        spec: The run's :class:`~.evaluate.EvalSpec`.
        battles: Validation battles a candidate (>= 1), from
            :data:`soldier_deap.rng.VALIDATION_FIRST_BATTLE`.
        by: ``"fitness"``, the run's fitness function, or ``"success"``, the
            share of battles won (then the fitness breaks ties).

    Returns:
        The index of the best candidate (ties: the one listed first) and every
        candidate's :class:`~soldier_deap.scores.Tally`, in order.
    """
    if battles < 1 or not candidates:
        raise ValueError(f"need candidates and battles >= 1, got {len(candidates)}, {battles}")
    order, tallies = _ranked(candidates, spec, battles, VALIDATION_FIRST_BATTLE, by)
    return order[0], tallies


def _ranked(candidates, spec, battles, first_battle, by):
    """``(order, tallies)``: candidate indices best first (ties: listed first), their tallies."""
    key = ranking(by, spec.fitness)
    tallies = tallies_of(candidates, replace(spec, battles=battles), 0, first_battle=first_battle)
    order = sorted(range(len(candidates)), key=lambda i: (key(tallies[i]), -i), reverse=True)
    return order, tallies
