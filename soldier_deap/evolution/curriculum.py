"""A curriculum of rules: training battles in which a shot from afar is worth less at first.

Every run since issue 13 ends on the same plateau: its soldiers shoot on sight
from about ten cells, where a hit is a coin toss, and none walks up to an enemy
that has not seen it, although that is worth seven points or more
(``docs/quality.md``). Under the default rules no step towards walking up pays:
walking up before the guard that stops it when seen walks into fire. Under
rules where the hit probability falls faster with distance (RULES 5's
``hit_slope``), walking up pays by itself, guard or no guard, because the
enemy's shots from afar rarely hit either.

So a curriculum (incremental evolution, the shaping of Gomez and Miikkulainen,
1997): the first ``G`` generations of a run train on rules whose ``hit_slope``
starts at ``start`` and goes linearly to the rules' own value, reached at
generation ``G``; from then on, the run trains on the rules themselves. The
``hit_floor`` may start lower too (``0``: a shot from afar never hits, so a
soldier must walk up to hit at all), eased alike. The
schedule is a function of the generation alone, so a seed still fixes a run,
with or without SCOOP and after a resume. Validation, the champion's choice,
polishing and every test use the rules themselves.
"""

from dataclasses import replace

from soldier_deap.rules import Rules

DEFAULT_START_SLOPE = 0.12
"""The ``hit_slope`` a curriculum starts from: three times the default. Measured on the shipped
typed champion (20,000 battles, ``docs/quality.md``): from 0.12 on, walking up and shooting from
the next cell, even into the enemy's fire, wins more than shooting on sight (56.6% against
54.0%; at 0.08, 54.4% against 56.5%), so the walk-up's first part pays by itself."""


def rules_at(rules, start_slope, generations, generation, start_floor=None):
    """The rules of training generation ``generation`` under a curriculum.

    Args:
        rules: The run's :class:`~soldier_deap.rules.Rules`.
        start_slope: ``hit_slope`` at generation 0 (a float >= 0).
        generations: The generations the curriculum lasts, ``G`` (an int; 0:
            no curriculum).
        generation: The generation (an int >= 0).
        start_floor: ``hit_floor`` at generation 0 (a float in 0..1), or
            ``None`` to keep the rules' own floor throughout.

    Returns:
        ``rules`` itself from generation ``G`` on (and when ``G`` is 0); before,
        ``rules`` with ``hit_slope = start + (rules.hit_slope - start) * g / G``
        (and ``hit_floor`` likewise from ``start_floor``).
    """
    if generations <= 0 or generation >= generations:
        return rules
    share = generation / generations

    def eased(start, own):
        return start + (own - start) * share

    floor = rules.hit_floor if start_floor is None else eased(start_floor, rules.hit_floor)
    return replace(rules, hit_slope=eased(start_slope, rules.hit_slope), hit_floor=floor)


def spec_at(spec, config, generation):
    """The :class:`~soldier_deap.evolution.evaluate.EvalSpec` of training generation ``generation``.

    ``config`` is the run's ``GPConfig`` (its ``curriculum``,
    ``curriculum_slope`` and ``curriculum_floor``); without a curriculum,
    ``spec`` itself.
    """
    if not config.curriculum:
        return spec
    rules = Rules.from_dict(dict(spec.rules))
    scheduled = rules_at(
        rules, config.curriculum_slope, config.curriculum, generation, config.curriculum_floor
    )
    if scheduled is rules:
        return spec
    return replace(spec, rules=tuple(sorted(scheduled.to_dict().items())))
