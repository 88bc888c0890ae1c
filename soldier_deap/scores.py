"""Scores of battles (RULES section 8): points, staged fitness, test rates.

Battles are first summed into a :class:`Tally` of counts, which adds up
exactly (every count is an integer, and points are kept in integer units of
1/20), so a long test can be scored chunk by chunk with flat memory and any
split of the battles gives the same result::

    total = Tally.empty()
    for chunk in chunks:
        total = total + Tally.from_outcomes(chunk, rules)
    points_fitness(total), staged_fitness(total)

The fitnesses a run can use are in :data:`FITNESSES`, by name.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass, fields
from typing import Any, NamedTuple

import numpy as np

from .cases import (  # noqa: F401 - lexicase's cases, long read from here
    APPROACH_CELLS,
    CASE_LEVELS,
    CLOSE_BANDS,
    approach_cases,
    battle_cases,
    case_scores,
    close_cases,
    survive_cases,
)
from .records import Outcomes
from .rules import DEFAULT_RULES, Rules

# Points of RULES 8, in units of 1/20 point so that sums are exact integers.
POINT_UNITS = 20
"""Points are counted in units of ``1 / POINT_UNITS``."""
_CELL = 1  # +1/20 per cell stood on besides the first
_FOUND = 200  # +10
_HIT_GIVEN = 1000  # +50, once, if it hit the enemy at least once
_WIN = 1000  # +50
_PERFECT = 1000  # +50 more for a win without being hit
_STEP_LEFT = 10  # +1/2 per step left after a win
_HIT_TAKEN = -300  # -15, once, if hit at least once
_LOSS = -1600  # -80

Z95 = 1.959963984540054
"""The two-sided 95% normal quantile used by :func:`wilson`."""


def battle_point_units(outcomes: Outcomes, rules: Rules = DEFAULT_RULES) -> np.ndarray:
    """Return each battle's points in units of 1/20 point (RULES 8).

    Args:
        outcomes: ``N`` battles.
        rules: The rules they were played under (``rules.steps`` gives the
            steps left after a win).

    Returns:
        ``int64[N]``: 20 times :func:`battle_points`, exactly.
    """
    win = outcomes.win.astype(np.int64)
    perfect = (outcomes.win & (outcomes.hits_taken == 0)).astype(np.int64)
    steps_left = np.int64(rules.steps) - outcomes.steps.astype(np.int64)
    return (
        _CELL * (outcomes.cells.astype(np.int64) - 1)
        + _FOUND * outcomes.found.astype(np.int64)
        + _HIT_GIVEN * (outcomes.hits_given > 0).astype(np.int64)
        + _WIN * win
        + _PERFECT * perfect
        + _STEP_LEFT * steps_left * win
        + _HIT_TAKEN * (outcomes.hits_taken > 0).astype(np.int64)
        + _LOSS * outcomes.loss.astype(np.int64)
    )


def battle_points(outcomes: Outcomes, rules: Rules = DEFAULT_RULES) -> np.ndarray:
    """Return each battle's points of the point-system fitness (RULES 8).

    Per battle: +1/20 for each cell stood on besides the first, +10 found,
    +50 if it hit the enemy at least once, +50 won, +50 won perfectly (a win
    without being hit), +1/2 for each step left after a win
    (``rules.steps - steps``), -15 if hit at least once, -80 lost. A battle in
    which both die scores the points of a win and of a loss.

    Args:
        outcomes: ``N`` battles.
        rules: The rules they were played under.

    Returns:
        ``float64[N]``, the points of each battle.
    """
    return battle_point_units(outcomes, rules) / float(POINT_UNITS)


@dataclass(frozen=True)
class Tally:
    """Counts over battles, the input of every fitness and rate (RULES 8).

    Tallies add exactly: ``Tally.from_outcomes(a) + Tally.from_outcomes(b)``
    equals the tally of ``a`` and ``b`` concatenated. ``sum(tallies,
    Tally.empty())`` (or plain ``sum(tallies)``) adds many.

    Attributes:
        n: Battles ``N``.
        found: ``F1``, battles in which the good soldier saw the enemy.
        wins: ``S1``, battles the bad soldier died (both-die included).
        perfect: ``P1``, wins without being hit.
        losses: ``D1``, battles the good soldier died (both-die included).
        draws: Battles neither died.
        hits_given_any: Battles in which the good soldier hit at least once.
        hits_taken_any: Battles in which it was hit at least once.
        steps_sum: Sum of the battles' lengths in steps.
        points_twentieths: Sum of the battles' points, in units of 1/20 point
            (an exact integer; :attr:`points_sum` is the float).
    """

    n: int = 0
    found: int = 0
    wins: int = 0
    perfect: int = 0
    losses: int = 0
    draws: int = 0
    hits_given_any: int = 0
    hits_taken_any: int = 0
    steps_sum: int = 0
    points_twentieths: int = 0

    @property
    def points_sum(self) -> float:
        """Sum of the battles' points (``float``)."""
        return self.points_twentieths / POINT_UNITS

    @classmethod
    def empty(cls) -> Tally:
        """Return the tally of no battles (the zero of ``+``)."""
        return cls()

    @classmethod
    def from_outcomes(cls, outcomes: Outcomes, rules: Rules = DEFAULT_RULES) -> Tally:
        """Count ``N`` battles played under ``rules``."""
        win = outcomes.win
        loss = outcomes.loss
        return cls(
            n=len(outcomes),
            found=int(np.count_nonzero(outcomes.found)),
            wins=int(np.count_nonzero(win)),
            perfect=int(np.count_nonzero(win & (outcomes.hits_taken == 0))),
            losses=int(np.count_nonzero(loss)),
            draws=int(np.count_nonzero(~win & ~loss)),
            hits_given_any=int(np.count_nonzero(outcomes.hits_given > 0)),
            hits_taken_any=int(np.count_nonzero(outcomes.hits_taken > 0)),
            steps_sum=int(outcomes.steps.sum(dtype=np.int64)),
            points_twentieths=int(battle_point_units(outcomes, rules).sum()),
        )

    def __deepcopy__(self, memo: dict) -> Tally:
        # Immutable: a copy would be equal in every way, and DEAP deep-copies an
        # individual (and so its tally) at every clone.
        return self

    def __add__(self, other: Tally) -> Tally:
        """Return the tally of both sets of battles."""
        if not isinstance(other, Tally):
            return NotImplemented
        return Tally(
            **{f.name: getattr(self, f.name) + getattr(other, f.name) for f in fields(self)}
        )

    def __radd__(self, other: Any) -> Tally:
        """Allow ``sum(tallies)``, which starts from ``0``."""
        if isinstance(other, int) and not isinstance(other, bool) and other == 0:
            return self
        return NotImplemented

    def to_dict(self) -> dict[str, int]:
        """Return the counts as a JSON-ready ``dict``."""
        return {f.name: getattr(self, f.name) for f in fields(self)}


def _require_battles(t: Tally) -> None:
    if t.n <= 0:
        raise ValueError("cannot score a tally of no battles (n = 0)")


def points_fitness(t: Tally) -> float:
    """Return the point-system fitness: the mean points per battle (RULES 8).

    Raises:
        ValueError: If the tally holds no battles.
    """
    _require_battles(t)
    return t.points_twentieths / (POINT_UNITS * t.n)


def _staged(t: Tally) -> tuple[int, float]:
    _require_battles(t)
    n = t.n
    f1_count = t.found  # F1
    f2_count = n - f1_count  # F2
    s1 = t.wins  # S1
    p1 = t.perfect  # P1
    d1 = t.losses  # D1
    s2 = n - s1  # S2
    f1 = f1_count / n
    # The stage boundaries f1 <= 0.5 and f1 <= 0.9, decided exactly on counts.
    if 2 * f1_count <= n:
        return 1, f1
    f2 = 5 * (f1_count - f2_count) + s1 + 2 * p1 + f1
    if 10 * f1_count <= 9 * n:
        return 2, f2
    f3 = 300 * (p1 - (d1 + s2)) + 100 * (s1 - (d1 + s2)) + 10 * p1 - 10 * f2_count + f2
    return 3, f3


def staged_fitness(t: Tally) -> tuple[int, float]:
    """Return the staged fitness ``(stage, value)`` (RULES 8).

    With ``f1 = F1/N``, ``F2 = N - F1``, ``S1`` wins, ``P1`` perfect wins,
    ``D1`` losses and ``S2 = N - S1``, all counts:

    - stage 1, value ``f1``, when ``f1 <= 0.5``;
    - stage 2, value ``f2 = 5*(F1 - F2) + S1 + 2*P1 + f1``, when ``f1 <= 0.9``;
    - stage 3, value ``f3 = 300*(P1 - (D1 + S2)) + 100*(S1 - (D1 + S2))
      + 10*P1 - 10*F2 + f2``, otherwise.

    The boundaries are decided exactly on the counts (``2*F1 <= N``,
    ``10*F1 <= 9*N``). Compared as a tuple (stage first), any stage-3 tally
    beats any stage-2 one, which beats any stage-1 one.

    Returns:
        ``(stage, value)``: ``stage`` an ``int`` in 1..3, ``value`` a ``float``.

    Raises:
        ValueError: If the tally holds no battles.
    """
    return _staged(t)


def staged_wins_fitness(t: Tally) -> tuple[int, float]:
    """Return the ``staged-wins`` fitness ``(stage, value)``: find, then win.

    It keeps the paper's first stage (finding the enemy in more than half the
    battles) but then scores what the test program measures, so that no stage
    pays a soldier for keeping out of fights (the hiding trap of
    ``docs/evolution.md``):

    - stage 1, value ``f1 = F1/N``, when ``2*F1 <= N`` (as :func:`staged_fitness`);
    - stage 2 otherwise, value ``(S1 + P1/2 - D1/10 + F1/10) / N``.

    A win is worth 1 and a perfect win 1.5, a loss costs 0.1: a fight is worth
    taking whenever it is won more than once for every ten times it is lost, so a soldier that
    draws every battle scores ``f1/10`` at most and any soldier that wins more
    than a few battles beats it. Compared stage first, as ``staged``.

    Returns:
        ``(stage, value)``: ``stage`` an ``int`` in 1..2, ``value`` a ``float``.

    Raises:
        ValueError: If the tally holds no battles.
    """
    _require_battles(t)
    n = t.n
    if 2 * t.found <= n:
        return 1, t.found / n
    return 2, (t.wins + 0.5 * t.perfect - 0.1 * t.losses + 0.1 * t.found) / n


def staged_paper_fitness(t: Tally) -> float:
    """Return the paper's staged fitness as one number (``f1``, ``f2`` or ``f3``).

    Not monotone across the stages (see RULES 8); kept for comparison.

    Raises:
        ValueError: If the tally holds no battles.
    """
    return _staged(t)[1]


def wilson(k: int, n: int, z: float = Z95) -> tuple[float, float]:
    """Return the Wilson score interval of ``k`` successes in ``n`` trials.

    Args:
        k: Successes, ``0 <= k <= n``.
        n: Trials, ``n >= 1``.
        z: The normal quantile (the default gives a 95% interval).

    Returns:
        ``(low, high)``, floats in [0, 1]; ``low`` is 0.0 when ``k == 0`` and
        ``high`` is 1.0 when ``k == n``.

    Raises:
        ValueError: If ``n < 1`` or ``k`` is outside ``0..n``.
    """
    k = int(k)
    n = int(n)
    if n < 1:
        raise ValueError(f"wilson needs n >= 1 trials, got n={n}")
    if not 0 <= k <= n:
        raise ValueError(f"wilson needs 0 <= k <= n, got k={k}, n={n}")
    p = k / n
    z2 = z * z
    denom = 1.0 + z2 / n
    centre = (p + z2 / (2 * n)) / denom
    half = z / denom * math.sqrt(p * (1.0 - p) / n + z2 / (4 * n * n))
    low = 0.0 if k == 0 else max(0.0, centre - half)
    high = 1.0 if k == n else min(1.0, centre + half)
    return low, high


def _rate(k: int, n: int) -> dict[str, float | int]:
    low, high = wilson(k, n)
    return {"count": int(k), "rate": k / n, "low": low, "high": high}


def rates(t: Tally) -> dict[str, Any]:
    """Return the test program's rates (RULES 8) with 95% Wilson intervals.

    Returns:
        A ``dict`` with ``"perfect"`` (``P1/N``), ``"success"`` (``S1/N``),
        ``"found"`` (``F1/N``), ``"killed"`` (``D1/N``) and ``"draws"``, each a
        ``dict`` of ``"count"``, ``"rate"``, ``"low"``, ``"high"``; plus
        ``"mean_steps"`` (mean battle length, ``float``) and ``"n"`` (``int``).

    Raises:
        ValueError: If the tally holds no battles.
    """
    _require_battles(t)
    n = t.n
    return {
        "perfect": _rate(t.perfect, n),
        "success": _rate(t.wins, n),
        "found": _rate(t.found, n),
        "killed": _rate(t.losses, n),
        "draws": _rate(t.draws, n),
        "mean_steps": t.steps_sum / n,
        "n": n,
    }


def summary(t: Tally, rules: Rules = DEFAULT_RULES) -> dict[str, Any]:
    """Return a JSON-ready summary of a test.

    Returns:
        :func:`rates` (``n``, ``perfect``, ``success``, ``found``, ``killed``,
        ``draws``, ``mean_steps``), plus ``"points"`` (the point-system
        fitness), ``"staged"`` (``{"stage", "value"}``), ``"staged_paper"``,
        ``"tally"`` (the counts) and ``"rules"`` (``rules.to_dict()``).

    Raises:
        ValueError: If the tally holds no battles.
    """
    out = rates(t)
    stage, value = staged_fitness(t)
    out["points"] = points_fitness(t)
    out["staged"] = {"stage": stage, "value": value}
    out["staged_paper"] = staged_paper_fitness(t)
    out["tally"] = t.to_dict()
    out["rules"] = rules.to_dict()
    return out


_RATE_LABELS = (
    ("perfect", "Perfect test"),
    ("success", "Successful test"),
    ("found", "Finding the enemy"),
    ("killed", "Getting killed"),
    ("draws", "Draws"),
)


def format_rates(t: Tally) -> str:
    """Return the rates as a small aligned text table, as the paper reports them.

    For example::

        Perfect test:      30.1% [29.9, 30.3]
        Successful test:   ...
        Finding the enemy: ...
        Getting killed:    ...
        Draws:             ...
        Battles:           400000, mean length 57.3 steps

    Raises:
        ValueError: If the tally holds no battles.
    """
    r = rates(t)
    width = max(len(label) for _, label in _RATE_LABELS) + 1
    lines = []
    for key, label in _RATE_LABELS:
        x = r[key]
        lines.append(
            f"{label + ':':<{width}} {100 * x['rate']:5.1f}% "
            f"[{100 * x['low']:.1f}, {100 * x['high']:.1f}]"
        )
    lines.append(f"{'Battles:':<{width}} {r['n']}, mean length {r['mean_steps']:.1f} steps")
    return "\n".join(lines)


class FitnessSpec(NamedTuple):
    """A fitness a run can use: how to compute it and its DEAP weights."""

    values: Callable[[Tally], tuple[float, ...]]
    """Function of a :class:`Tally` returning the DEAP fitness values."""
    weights: tuple[float, ...]
    """The weights of the DEAP fitness class (all maximised)."""


def points_values(t: Tally) -> tuple[float]:
    """Return ``(points_fitness(t),)``, the DEAP values of the ``points`` fitness."""
    return (points_fitness(t),)


def staged_values(t: Tally) -> tuple[float, float]:
    """Return ``(stage, value)`` as floats, the DEAP values of the ``staged`` fitness."""
    stage, value = staged_fitness(t)
    return (float(stage), value)


def staged_wins_values(t: Tally) -> tuple[float, float]:
    """Return ``(stage, value)`` as floats, the DEAP values of ``staged-wins``."""
    stage, value = staged_wins_fitness(t)
    return (float(stage), value)


def staged_paper_values(t: Tally) -> tuple[float]:
    """Return ``(staged_paper_fitness(t),)``, the values of ``staged-paper``."""
    return (staged_paper_fitness(t),)


FITNESSES: dict[str, FitnessSpec] = {
    "points": FitnessSpec(points_values, (1.0,)),
    "staged": FitnessSpec(staged_values, (1.0, 1.0)),
    "staged-paper": FitnessSpec(staged_paper_values, (1.0,)),
    "staged-wins": FitnessSpec(staged_wins_values, (1.0, 1.0)),
}
"""Fitness name -> ``(values function of a Tally, DEAP weights)``; ``staged`` is the default."""

DEFAULT_FITNESS = "staged"
"""The fitness a run uses unless told otherwise (RULES 8)."""


def get_fitness(name: str) -> FitnessSpec:
    """Return the :class:`FitnessSpec` named ``name`` (a key of :data:`FITNESSES`).

    Raises:
        ValueError: For an unknown name; the message lists the known ones.
    """
    try:
        return FITNESSES[name]
    except (KeyError, TypeError):
        raise ValueError(
            f"unknown fitness {name!r}; known: {', '.join(sorted(FITNESSES))}"
        ) from None
