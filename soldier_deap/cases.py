"""Lexicase selection's test cases: a score of each battle, higher is better.

Where :mod:`.scores` sums battles into one fitness, these keep every battle
apart, one case (or two, ``approach``) each, so lexicase can select on them
one at a time. The levels follow the staging of the fitnesses (finding first,
then hitting, then winning); :data:`CASE_LEVELS` names them (``--cases``).
"""

from __future__ import annotations

import numpy as np

from .records import Outcomes


def battle_cases(outcomes: Outcomes) -> np.ndarray:
    """Return each battle's score as a test case of lexicase selection.

    The levels follow the staging of the fitnesses: ``0`` not found, ``1``
    found, ``2`` hit the enemy at least once, ``3`` won, ``4`` won without
    being hit (a battle in which both die is a win that was hit: ``3``).

    Args:
        outcomes: ``N`` battles.

    Returns:
        ``int8[N]``, each in ``0..4``; higher is better.
    """
    found = outcomes.found.astype(np.int8)
    hit = (outcomes.hits_given > 0).astype(np.int8)
    win = outcomes.win.astype(np.int8)
    perfect = (outcomes.win & (outcomes.hits_taken == 0)).astype(np.int8)
    # a hit implies found and a win implies a hit, so the sum is the level
    return found + hit + win + perfect


def survive_cases(outcomes: Outcomes) -> np.ndarray:
    """Return each battle's score as a lexicase case that ranks a draw above a loss.

    ``0`` not found; once found: ``1`` lost without hitting the enemy, ``2``
    lost having hit it, ``3`` a draw without a hit, ``4`` a draw with one,
    ``5`` won (a battle in which both die included), ``6`` won without being
    hit. The staging of :func:`battle_cases` is kept (finding first, a win
    above anything short of it); only a fight survived now ranks above a
    fight lost.

    Args:
        outcomes: ``N`` battles.

    Returns:
        ``int8[N]``, each in ``0..6``; higher is better.
    """
    found = outcomes.found
    hit = (outcomes.hits_given > 0).astype(np.int8)
    perfect = (outcomes.win & (outcomes.hits_taken == 0)).astype(np.int8)
    alive = ~outcomes.loss
    level = np.where(outcomes.win, 5 + perfect, 1 + hit + 2 * alive.astype(np.int8))
    return np.where(found, level, 0).astype(np.int8)


CLOSE_BANDS = (64, 25, 4)
"""Squared distances (8, 5 and 2 cells) that part the free first shots of :func:`close_cases`."""


def close_cases(outcomes: Outcomes) -> np.ndarray:
    """Return each battle's :func:`survive_cases` level, ties broken by a free shot's distance.

    The level is ``5 * survive + band``: the outcome decides first, as in
    :func:`survive_cases`; among battles of one outcome, ``band`` is ``0``
    when the fight did not open with a free shot (``Outcomes.unseen_shot``
    -1), else ``1`` from farther than 8 cells, ``2`` from 5 to 8, ``3`` from 2
    to 5, ``4`` from 2 cells or closer (:data:`CLOSE_BANDS`). So lexicase
    prefers, of two soldiers that won (or lost) a battle alike, the one that
    walked closer to an enemy that did not see it before the first shot: a
    step towards walking up that the outcome alone does not reward.

    Args:
        outcomes: ``N`` battles.

    Returns:
        ``int8[N]``, each in ``0..34``; higher is better.
    """
    shot = outcomes.unseen_shot.astype(np.int64)
    band = np.where(shot < 0, 0, 1 + sum((shot <= d2).astype(np.int64) for d2 in CLOSE_BANDS))
    return (5 * survive_cases(outcomes).astype(np.int64) + band).astype(np.int8)


APPROACH_CELLS = 15
"""Cells at and beyond which a free first shot gets the least closeness (:func:`approach_cases`)."""


def approach_cases(outcomes: Outcomes) -> np.ndarray:
    """Return two cases a battle: its :func:`survive_cases` level, then a free shot's closeness.

    Unlike :func:`close_cases`, the closeness is a case of its own, not a tie
    breaker inside one outcome: in a random half of lexicase's order it is
    met before the outcome, so a soldier that walks up to an enemy that has
    not seen it before the first shot is selected even while walking up
    still loses it battles (the stepping stone the walk-up edit lacks,
    ``docs/quality.md``). The closeness level of a battle is ``0`` when the
    fight did not open with a free shot (``Outcomes.unseen_shot`` -1), else
    ``1 + max(0, APPROACH_CELLS - c)`` where ``c`` is the shot's distance
    rounded up to whole cells (``1..15``; 15 from the next cell).

    Args:
        outcomes: ``N`` battles.

    Returns:
        ``int8[2 N]``: battle ``i``'s survive level (``0..6``) at ``2 i`` and
        its closeness level (``0..15``) at ``2 i + 1``, so that the cases of
        consecutive battles stay consecutive (a pack of individuals' battles
        reshapes to one row each); higher is better.
    """
    shot = outcomes.unseen_shot.astype(np.int64)
    cells = np.ceil(np.sqrt(np.maximum(shot, 0))).astype(np.int64)
    closeness = np.where(shot < 0, 0, 1 + np.maximum(0, APPROACH_CELLS - cells))
    return np.stack([survive_cases(outcomes), closeness.astype(np.int8)], axis=1).reshape(-1)


CASE_LEVELS = {
    "staged": battle_cases,
    "survive": survive_cases,
    "close": close_cases,
    "approach": approach_cases,
}
"""Name -> function ``Outcomes -> int8[N]`` (``int8[2 N]`` for ``approach``): lexicase's cases."""


def case_scores(outcomes: Outcomes, levels: str = "staged") -> np.ndarray:
    """Return each battle's lexicase case score under the levels named ``levels``.

    Args:
        outcomes: ``N`` battles.
        levels: A name of :data:`CASE_LEVELS` (``True``: ``"staged"``).

    Returns:
        ``int8[N]``, higher is better.

    Raises:
        ValueError: For an unknown ``levels``.
    """
    levels = "staged" if levels is True else levels
    if levels not in CASE_LEVELS:
        known = ", ".join(CASE_LEVELS)
        raise ValueError(f"unknown case levels {levels!r}; known: {known}")
    return CASE_LEVELS[levels](outcomes)
