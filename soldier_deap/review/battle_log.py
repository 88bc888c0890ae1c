"""Battle logs: one battle replayed exactly by the reference engine, as JSON Lines.

A battle is fixed by the behaviour, the map, the rules, the seed and the
battle's index (RULES 11), so any battle can be played again step by step.
:func:`battle_log` plays it with :class:`~soldier_deap.engine.reference.Battle`
and returns one JSON-ready ``dict`` per step, step 0 being the start (the
keys are listed in ``docs/replays.md``). Step 0 also holds a ``header`` (what
was played, enough to play it again: :func:`rerun`); the last step holds the
``outcome``. :func:`find_battle` finds a battle of a kind (the first loss, the
first perfect win, ...) quickly with the fast engine.
"""

import json
import os

import numpy as np
from deap import gp

from soldier_deap import rng
from soldier_deap.arena import get_arena, parse_map
from soldier_deap.atomic import (
    InputFileError,
    dumps,
    from_strict_json,
    read_input,
    to_strict_json,
    write_text,
)
from soldier_deap.engine.reference import Battle, compile_program
from soldier_deap.programs.files import (
    Behaviour,
    behaviour_text,
    format_behaviour,
    parse_behaviour,
)
from soldier_deap.records import BattleRecord
from soldier_deap.rules import DEFAULT_RULES, Rules

LOG_FORMAT = "soldier-deap battle log"
LOG_VERSION = 1

PICKS = {
    "first-loss": lambda o: o.loss,
    "first-perfect": lambda o: o.perfect,
    "first-win": lambda o: o.win,
    "first-draw": lambda o: o.draw,
}
"""The battles :func:`find_battle` can look for, and their test (on ``Outcomes`` arrays
or on one :class:`~soldier_deap.records.BattleRecord`)."""


def _gene_table(behaviour, trees, arena):
    """The genes in the order the events' ``gene`` numbers them: context and program."""
    if behaviour is None or behaviour.context is None:
        contexts_ = [None] * len(trees)
    elif behaviour.context.has_points:
        contexts_ = [list(p) for p in behaviour.contexts_]
    else:
        contexts_ = list(behaviour.context.labels(arena))
    return [{"context": c, "program": str(t)} for c, t in zip(contexts_, trees, strict=True)]


def result_name(record):
    """Return ``"win"``, ``"perfect win"``, ``"loss"``, ``"both died"`` or ``"draw"``."""
    if record.win and record.loss:
        return "both died"
    if record.win:
        return "perfect win" if record.perfect else "win"
    return "loss" if record.loss else "draw"


def battle_log(
    behaviour_or_trees, arena, seed, battle, pset=None, selector=None, rules=DEFAULT_RULES
):
    """Play one battle with the reference engine and return its log.

    Args:
        behaviour_or_trees: A :class:`~soldier_deap.programs.files.Behaviour`
            (its set and selector are used), or one ``gp.PrimitiveTree`` or a
            list of them (the genes, with ``pset`` and ``selector``).
        arena: The :class:`~soldier_deap.arena.Arena` to play on.
        seed: The run's seed (``int >= 0``).
        battle: The battle's index (``int >= 0``), e.g. from :func:`find_battle`.
        pset: The primitive set of the trees (needed for trees).
        selector: The selector of several genes (``None`` for one program).
        rules: The :class:`~soldier_deap.rules.Rules`.

    Returns:
        ``list[dict]`` of ``steps + 1`` events, step 0 (the start, with
        ``header``) to the last step (with ``outcome``); JSON-ready.
    """
    behaviour, text = None, None
    if isinstance(behaviour_or_trees, Behaviour):
        behaviour = behaviour_or_trees
        pset = behaviour.pset(rules)
        trees, selector = behaviour.for_arena(arena, rules)
        text = behaviour_text(behaviour, comments=False)
    else:
        trees = behaviour_or_trees
        trees = [trees] if isinstance(trees, gp.PrimitiveTree) else list(trees)
        if pset is None:
            raise ValueError("battle_log of trees needs their pset")
        if len(trees) == 1 and selector is None:
            text = format_behaviour(trees[0], pset.set_name)
    programs = [compile_program(tree, pset) for tree in trees]
    record = Battle(programs, arena, rules, int(seed), int(battle), selector).play(True)
    events = record.trajectory
    header = {
        "format": LOG_FORMAT,
        "version": LOG_VERSION,
        "map": arena.map.name,
        "map_text": arena.map.text,
        "seed": int(seed),
        "battle": int(battle),
        "rules": rules.to_dict(),
        "set": pset.set_name,
        "source": behaviour.source if behaviour is not None else None,
        "behaviour": text,
        "genes": _gene_table(behaviour, trees, arena),
    }
    events[0] = {"step": 0, "header": header, **events[0]}
    events[-1]["outcome"] = {**record.to_dict(), "result": result_name(record)}
    # A register that overflowed holds inf or NaN: as read_log returns them (every NaN
    # the one math.nan), so that a log and its rerun compare equal.
    return from_strict_json(to_strict_json(events))


def log_record(events):
    """Return the :class:`~soldier_deap.records.BattleRecord` of a log (from its outcome)."""
    outcome = dict(events[-1]["outcome"])
    outcome.pop("result")
    return BattleRecord(**outcome)


def rerun(events):
    """Play the battle of a log again from its header; return the new log.

    ``events`` is a log as :func:`battle_log` or :func:`read_log` returns it; a
    log replays to an equal log. Raises ``ValueError`` when the header does not
    hold the behaviour's text (trees logged with a selector of their own).
    """
    header = events[0].get("header") if events else None
    if not header or not header.get("behaviour"):
        raise ValueError("this log's header does not hold the behaviour, so it cannot be rerun")
    rules = Rules.from_dict(header["rules"])
    source = header["source"] or "<log>"
    behaviour = parse_behaviour(header["behaviour"], source, header["set"], rules)
    played = behaviour if header["source"] is not None else behaviour.tree  # trees were logged
    pset = behaviour.pset(rules)
    return battle_log(played, _arena(header), header["seed"], header["battle"], pset, rules=rules)


def _arena(header):
    name = header["map"]
    return get_arena(parse_map(header["map_text"], name=name, source=f"log map {name}"))


def write_log(path, events):
    """Write ``events`` (a list of JSON-ready dicts) to ``path`` as JSON Lines, atomically."""
    write_text(path, "".join(dumps(event) + "\n" for event in events))


def read_log(path):
    """Read a JSON Lines battle log; return its events (``list[dict]``).

    The log is strict JSON: non-finite register values are the strings
    ``"NaN"``, ``"Infinity"``, ``"-Infinity"``, read back as floats
    (:func:`soldier_deap.atomic.from_strict_json`). Raises ``ValueError``
    naming the file and line for a line that is not a JSON object, or for
    steps that do not run 0, 1, 2, ..., and for a path that is not a
    regular file.
    """
    path = os.fspath(path)
    events = []
    try:
        text = read_input(path, "battle log").decode("utf-8")
    except InputFileError as error:
        raise ValueError(str(error)) from None
    except UnicodeDecodeError as error:
        raise ValueError(f"{path}: not UTF-8 text ({error.reason} at byte {error.start})") from None
    # lines end at LF only, as json.dumps writes them (str.splitlines would split at U+2028)
    for number, line in enumerate(text.split("\n"), 1):
        if not line.strip():
            continue
        try:
            event = from_strict_json(json.loads(line))
        except (json.JSONDecodeError, RecursionError) as error:
            raise ValueError(f"{path}:{number}: not a JSON line ({error})") from None
        if not isinstance(event, dict) or event.get("step") != len(events):
            raise ValueError(f"{path}:{number}: expected the event of step {len(events)}")
        events.append(event)
    if not events:
        raise ValueError(f"{path}: an empty battle log")
    return events


def find_battle(
    behaviour,
    arena,
    seed,
    pick,
    first=rng.TEST_FIRST_BATTLE,
    limit=100_000,
    rules=DEFAULT_RULES,
):
    """Find the first battle of a kind with the fast engine.

    Args:
        behaviour: A :class:`~soldier_deap.programs.files.Behaviour`.
        arena: The :class:`~soldier_deap.arena.Arena`.
        seed: The run's seed.
        pick: A key of :data:`PICKS` (``first-loss``, ``first-perfect``,
            ``first-win``, ``first-draw``).
        first: The first battle index searched (default: the test battles').
        limit: How many battles to search at most.
        rules: The :class:`~soldier_deap.rules.Rules`.

    Returns:
        ``(index, searched)``: the battle's index (``int``) and how many
        battles were played to find it.

    Raises:
        ValueError: For an unknown ``pick``, or when no battle of the first
            ``limit`` is of the kind.
    """
    from soldier_deap.engine.play import play

    if pick not in PICKS:
        raise ValueError(f"unknown pick {pick!r} (picks: {', '.join(PICKS)})")
    trees, selector = behaviour.for_arena(arena, rules)
    pset = behaviour.pset(rules)
    start, chunk = first, 250
    while start < first + limit:
        size = min(chunk, first + limit - start)
        outcomes = play(
            trees, arena, rules, seed, size, pset=pset, selector=selector, first_battle=start
        )
        hits = np.flatnonzero(PICKS[pick](outcomes))
        if hits.size:
            return int(outcomes.battle[hits[0]]), int(hits[0]) + 1 + start - first
        start, chunk = start + size, min(4 * chunk, 16_000)
    what = {"first-perfect": "perfect win"}.get(pick, pick[6:])
    raise ValueError(f"no {what} in battles {first}..{first + limit - 1} of seed {seed}")
