"""Engagements: how a behaviour's fights begin, read off its battle logs.

A soldier's four test rates say how often it wins, not why it loses. The
opening of a fight says much of that: whether the good soldier fired the
first aimed shot while unseen (the bad soldier only turns towards a shot it
heard, RULES 6, so a first shot from outside its arc is a free one), whether
both fired at once (the enemy was facing it when they met), or whether the
enemy fired first; and from how far, since the chance to hit falls with the
distance (RULES 5). :func:`engagements` replays test battles with the
reference engine (:func:`~soldier_deap.review.battle_log.battle_log`) and
counts, for each opening, the battles, the mean distance of that first shot
and how they ended; :func:`engagement_table` prints it.
"""

import math

from soldier_deap import rng
from soldier_deap.review.battle_log import battle_log
from soldier_deap.rules import DEFAULT_RULES

OPENINGS = ("good first", "both at once", "bad first", "no shot")
"""The openings of a battle, by who fired the first shot at a soldier it saw."""


def opening(events):
    """Return how the battle of a log began: ``(opening, distance)``.

    Args:
        events: A battle log (``list[dict]``, as
            :func:`~soldier_deap.review.battle_log.battle_log` returns).

    Returns:
        ``(name, distance)``: a name of :data:`OPENINGS`, and the Euclidean
        distance (``float``) between the soldiers' cells at the start of the
        step of that first aimed shot (``None`` for ``"no shot"``).
    """
    cells = events[0]["good"][:2], events[0]["bad"][:2]
    for event in events[1:]:
        good, bad = bool(event.get("good_aimed")), bool(event.get("bad_shot"))
        if good or bad:
            name = "both at once" if good and bad else "good first" if good else "bad first"
            (gx, gy), (bx, by) = cells
            return name, math.hypot(gx - bx, gy - by)
        # shots are resolved on the cells at the start of the step (RULES 5)
        cells = event["good"][:2], event["bad"][:2]
    return "no shot", None


def engagements(behaviour, arena, seed=0, battles=1000, first=None, rules=DEFAULT_RULES):
    """Count how ``battles`` test battles of a behaviour begin and end.

    Args:
        behaviour: A :class:`~soldier_deap.programs.files.Behaviour`.
        arena: The :class:`~soldier_deap.arena.Arena`.
        seed: The test seed (``int >= 0``), as ``soldier-deap test --seed``.
        battles: How many battles (``int >= 1``), from ``first``.
        first: The first battle's index (default: the test battles',
            :data:`soldier_deap.rng.TEST_FIRST_BATTLE`).
        rules: The :class:`~soldier_deap.rules.Rules`.

    Returns:
        ``dict`` opening name (:data:`OPENINGS`) -> ``dict`` with ``battles``,
        ``distances`` (``list[float]``, one a battle with a shot), and the
        counts ``win``, ``perfect``, ``loss`` of those battles (a battle in
        which both die counts as a win and a loss, as in RULES 8).

    Raises:
        ValueError: For ``battles < 1``.
    """
    if battles < 1:
        raise ValueError(f"engagements need battles >= 1, got {battles}")
    first = rng.TEST_FIRST_BATTLE if first is None else int(first)
    summary = {
        name: {"battles": 0, "distances": [], "win": 0, "perfect": 0, "loss": 0}
        for name in OPENINGS
    }
    for battle in range(first, first + int(battles)):
        events = battle_log(behaviour, arena, seed, battle, rules=rules)
        name, distance = opening(events)
        outcome = events[-1]["outcome"]
        row = summary[name]
        row["battles"] += 1
        if distance is not None:
            row["distances"].append(distance)
        row["win"] += bool(outcome["win"])
        row["perfect"] += bool(outcome["win"]) and outcome["hits_taken"] == 0
        row["loss"] += bool(outcome["loss"])
    return summary


def engagement_table(summary):
    """Format :func:`engagements`' counts as a Markdown table (a ``str``).

    One row an opening that happened: its battles (and share of all), the mean
    distance of the first shot, and the success, perfect and killed rates of
    those battles.
    """
    total = sum(row["battles"] for row in summary.values())
    lines = [
        "| opening | battles | share | first shot's distance | success | perfect | killed |",
        "|---|---|---|---|---|---|---|",
    ]
    for name in OPENINGS:
        row = summary[name]
        n = row["battles"]
        if not n:
            continue
        distances = row["distances"]
        distance = f"{sum(distances) / len(distances):.1f}" if distances else "-"
        lines.append(
            f"| {name} | {n} | {100 * n / total:.1f}% | {distance} | "
            f"{100 * row['win'] / n:.1f}% | {100 * row['perfect'] / n:.1f}% | "
            f"{100 * row['loss'] / n:.1f}% |"
        )
    return "\n".join(lines)
