"""The paper's test of a behaviour: many battles on indices no evolution trains on.

``soldier-deap test`` prints what :func:`test_behaviour` returns; the studies
(:mod:`soldier_deap.reproduce`) test their champions with it on every map.
"""

import argparse
import sys

from soldier_deap import rng
from soldier_deap.arena import DEFAULT_MAP, get_arena
from soldier_deap.argtypes import non_negative_int, positive_int
from soldier_deap.programs.files import load_behaviour
from soldier_deap.rules import DEFAULT_RULES


def test_behaviour(behaviour, arena, battles, seed, engine="fast", rules=DEFAULT_RULES, bar=True):
    """Play ``battles`` test battles of ``behaviour`` and return their ``scores.Tally``.

    Args:
        behaviour: A :class:`soldier_deap.programs.files.Behaviour` (a loaded file).
        arena: The map's :class:`soldier_deap.arena.Arena`.
        battles: How many battles: indices ``rng.TEST_FIRST_BATTLE`` onwards.
        seed: The test seed (the battles' starting places and dice).
        engine: ``"fast"`` (numba) or ``"reference"`` (plain Python, the same battles).
        rules: The rules' parameters.
        bar: Whether to show a progress bar on stderr.

    Raises:
        BehaviourFileError: If the behaviour cannot play ``arena`` (a contextual
            soldier's genes are tied to its training map's rooms).
    """
    first = rng.TEST_FIRST_BATTLE
    pset = behaviour.pset(rules)
    trees, selector = behaviour.for_arena(arena, rules)
    if engine == "reference":
        from soldier_deap.engine.reference import tally_reference

        indices = range(first, first + battles)
        if bar:
            indices = _progress(indices, battles)
        return tally_reference(trees, pset, arena, rules, seed, indices, selector)
    from soldier_deap.engine.play import tally

    progress = None
    if bar:
        from tqdm import tqdm

        progress_bar = tqdm(total=battles, unit="battle", unit_scale=True, file=sys.stderr)

        def progress(done):
            progress_bar.update(done)

    try:
        return tally(
            trees,
            arena,
            rules,
            seed,
            battles,
            pset=pset,
            selector=selector,
            first_battle=first,
            progress=progress,
        )
    finally:
        if bar:
            progress_bar.close()


def _progress(iterable, total):
    from tqdm import tqdm

    return tqdm(iterable, total=total, unit="battle", unit_scale=True, file=sys.stderr)


def script_arguments(description, script, argv=None):
    """Parse an analysis script's ``behaviour [--battles N] [--seed S] [--map M]``.

    ``--battles`` defaults to 1,000, ``--seed`` to 0, ``--map`` to the default map.
    Returns ``(args, behaviour, arena)``, or ``None`` once the error (a missing or bad
    behaviour file, an unknown map) is printed on stderr as ``script: error: ...``.
    """
    parser = argparse.ArgumentParser(description=description)
    parser.add_argument("behaviour", help="a behaviour file, or a shipped example name")
    parser.add_argument(
        "--battles", type=positive_int, default=1000, help="test battles (default 1000)"
    )
    parser.add_argument("--seed", type=non_negative_int, default=0, help="test seed (default 0)")
    parser.add_argument("--map", default=DEFAULT_MAP, help=f"map (default {DEFAULT_MAP})")
    args = parser.parse_args(argv)
    try:
        return args, load_behaviour(args.behaviour), get_arena(args.map)
    except (OSError, ValueError) as error:
        print(f"{script}: error: {error}", file=sys.stderr)
        return None
