"""How the enemy first saw the soldier, what the soldier knew then, and how it ended.

    python experiments/first_sight.py champion_sneaker --battles 2000

plays test battles of a behaviour in the reference engine and stops at the first step
whose start has the enemy seeing the soldier (after the enemy's turn to a shot it
heard, as it decides, RULES 6). Each battle falls in one class:

- *it knew where the enemy was*: the soldier had seen the enemy before that step (most
  often its own first shot from a walk-up made the enemy turn and see it), facing the
  enemy or not;
- *both at once, first sight*: it had never seen the enemy, and sees it now: they saw
  each other at the same step;
- *the enemy first*: it had never seen the enemy and does not see it now;
- *never seen by the enemy*.

For each class: its share of the battles, the share of those the soldier won, and the
median distance at that step. ``docs/quality.md`` (session 16) quotes the table.
"""

import statistics
import sys

from soldier_deap import codes, rng
from soldier_deap.engine.reference import Battle, compile_program
from soldier_deap.review.testing import script_arguments
from soldier_deap.rules import DEFAULT_RULES

CLASSES = (
    "it knew where the enemy was, facing it",
    "it knew where the enemy was, facing away",
    "both at once, first sight",
    "the enemy first",
    "never seen by the enemy",
)


def _sighted(battle):
    # the class of the step about to be played, or None while the enemy does not see it
    bad, good, arena = battle.bad, battle.good, battle.arena
    facing = bad.heard_direction or bad.facing  # the turn it makes as it decides
    if not arena.sees[facing - 1, bad.cell, good.cell]:
        return None
    sees = battle.good_sees()
    if good.seen:
        return CLASSES[0] if sees else CLASSES[1]
    return CLASSES[2] if sees else CLASSES[3]


def first_sights(behaviour, arena, seed=0, battles=1000, rules=DEFAULT_RULES):
    """Classify ``battles`` test battles of ``behaviour`` (a ``programs.files`` behaviour).

    Returns ``{class: (battles, won, distances)}`` for the classes of :data:`CLASSES`
    that occur: the count (int), how many of them the soldier won (int), and the
    distance between the soldiers at the first sight of each (list of float).
    """
    trees, selector = behaviour.for_arena(arena, rules)
    pset = behaviour.pset(rules)
    programs = [compile_program(tree, pset) for tree in trees]
    found = {}
    for index in range(rng.TEST_FIRST_BATTLE, rng.TEST_FIRST_BATTLE + battles):
        battle = Battle(programs, arena, rules, seed, index, selector)
        kind, distance = None, None
        while battle.t < rules.steps:
            if kind is None:
                kind = _sighted(battle)
                if kind is not None:
                    distance = arena.distance(battle.good.cell, battle.bad.cell)
            battle.step(events=False)
            if battle.good.health >= codes.DEAD or battle.bad.health >= codes.DEAD:
                break
        kind = kind or CLASSES[4]
        count, won, distances = found.get(kind, (0, 0, []))
        if distance is not None:
            distances.append(distance)
        found[kind] = (count + 1, won + int(battle.bad.health >= codes.DEAD), distances)
    return found


def table(found, battles):
    """Markdown lines of :func:`first_sights`' result over ``battles`` battles."""
    lines = ["| first sight | battles | won | median distance |", "|---|---|---|---|"]
    for kind in CLASSES:
        if kind not in found:
            continue
        count, won, distances = found[kind]
        median = f"{statistics.median(distances):.1f}" if distances else "-"
        lines.append(
            f"| {kind} | {100 * count / battles:.1f}% | {100 * won / count:.1f}% | {median} |"
        )
    return lines


def main(argv=None):
    """Print the table for ``argv``'s behaviour; return the exit status."""
    parsed = script_arguments(__doc__.splitlines()[0], "first_sight.py", argv)
    if parsed is None:
        return 2
    args, behaviour, arena = parsed
    found = first_sights(behaviour, arena, args.seed, args.battles)
    print("\n".join(table(found, args.battles)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
