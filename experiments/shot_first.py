"""In the battles the enemy opens, what the soldier knew and did.

    python experiments/shot_first.py runs/sneak2/strong-sneak-approach-range/seed-501/best.txt

plays test battles of a behaviour in the reference engine, each to its opening (the
first aimed shot, ``soldier_deap.review.engagements``), and sorts the battles the enemy
opened (it shot at a soldier that did not shoot at it) by what the soldier knew then:
whether it had seen the enemy, whether ``R2`` held the enemy's facing, whether it had
fired a blind shot (the enemy turns to every shot it hears, RULES 6), whether it faced
the enemy, and whether a ``SNEAK_UP`` step had taken it into the cone it knew of (the
step ``MOVE_TO`` makes where no hidden way in exists). ``docs/quality.md`` (session 13)
quotes its counts.
"""

import sys
from collections import Counter

from soldier_deap import rng
from soldier_deap.review.battle_log import battle_log
from soldier_deap.review.engagements import opening
from soldier_deap.review.testing import script_arguments
from soldier_deap.rules import DEFAULT_RULES


def _reason(name, events, arena):
    # what the soldier knew when the battle of ``events`` opened as ``name``
    if name == "no shot":
        return "no opening"
    if name != "bad first":
        return "the soldier shot first, or both at once"
    blind = into_cone = False
    for event in events[1:]:
        blind = blind or (event["good_shot"] and not event["good_aimed"])
        if event["bad_shot"]:  # the opening: the enemy's shot, none of the soldier's aimed
            break
        if event["action"] == "SNEAK_UP" and event["moved"] and event["seen"]:
            x, y, facing = (int(r) for r in event["registers"][:3])
            cell = arena.cell(*event["good"][:2])
            into_cone = into_cone or bool(arena.sees[facing - 1, arena.cell(x, y), cell])
    if not event["seen"]:
        return "enemy first: never saw it"
    return "enemy first: had seen it, " + ", ".join(
        ("R2 right" if int(event["registers"][2]) == event["bad"][2] else "R2 stale",
         "a blind shot before" if blind else "no blind shot",
         "sees it" if event["good_sees"] else "facing away",
         "a SNEAK_UP step into the known cone" if into_cone
         else "no SNEAK_UP step into the known cone")
    )  # fmt: skip


def why_shot_first(behaviour, arena, seed=0, battles=1000, rules=DEFAULT_RULES):
    """Count the openings of ``battles`` test battles; return a ``Counter`` of reasons (str)."""
    counts = Counter()
    for index in range(rng.TEST_FIRST_BATTLE, rng.TEST_FIRST_BATTLE + battles):
        events = battle_log(behaviour, arena, seed, index, rules=rules)
        name, _ = opening(events)
        counts[_reason(name, events, arena)] += 1
    return counts


def main(argv=None):
    """Print the reasons' table for ``argv``'s behaviour; return the exit status."""
    parsed = script_arguments(__doc__.splitlines()[0], "shot_first.py", argv)
    if parsed is None:
        return 2
    args, behaviour, arena = parsed
    counts = why_shot_first(behaviour, arena, args.seed, args.battles)
    print("| battles | opening |\n|---|---|")
    for reason, count in counts.most_common():
        print(f"| {count} | {reason} |")
    return 0


if __name__ == "__main__":
    sys.exit(main())
