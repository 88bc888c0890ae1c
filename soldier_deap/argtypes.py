"""``argparse`` types shared by the command line and the experiment scripts.

Every count has an upper bound, checked before anything runs, so a typo such
as ``--test-battles 2**64`` is refused at once with the bound in the message
instead of running for ever or failing after the evolution. Seeds and battle
indices are 64-bit (RULES 11 draws every battle's randomness from
``(seed, battle)`` as unsigned 64-bit words): they must be below ``2**64``,
else they would wrap around and play the battles of a smaller number.
"""

import argparse
import math

SEED_LIMIT = 2**64
"""Seeds and battle indices are below this (they are unsigned 64-bit words)."""

MAX_POPULATION = 1_000_000
MAX_BATTLES = 100_000  # per evaluation of one individual
MAX_TEST_BATTLES = 1_000_000_000  # hours of play on one core
MAX_VALIDATION_BATTLES = 1_000_000
MAX_SHOW_BATTLES = 10_000_000  # hit counts are gathered battle by battle
MAX_GENERATIONS = 100_000_000
MAX_WORKERS = 4096
MAX_DELAY = 60.0  # seconds between ASCII frames
DIGIT_LIMIT = 30
"""Integers on the command line have at most this many digits (more is never a count,
and Python's own limit of 4300 would give an error without the option's name)."""


def _integer(text):
    text = str(text).strip()
    digits = text.lstrip("+-")
    if len(digits) > DIGIT_LIMIT:
        raise argparse.ArgumentTypeError(
            f"expected an integer of at most {DIGIT_LIMIT} digits, got {len(digits)} digits"
        )
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected an integer, got {text!r}") from None


def bounded_int(low, high, what="an integer"):
    """An ``argparse`` type: an integer in ``low..high`` (``high`` included)."""

    def check(text):
        value = _integer(text)
        if not low <= value <= high:
            raise argparse.ArgumentTypeError(f"must be {what} in {low}..{high}, got {value}")
        return value

    check.__name__ = f"int_{low}_{high}"
    return check


def positive_int(text):
    """An integer >= 1, or an ``argparse`` error naming the value."""
    value = _integer(text)
    if value < 1:
        raise argparse.ArgumentTypeError(f"must be a positive integer, got {value}")
    return value


def non_negative_int(text):
    """An integer >= 0, or an ``argparse`` error naming the value."""
    value = _integer(text)
    if value < 0:
        raise argparse.ArgumentTypeError(f"must be a non-negative integer, got {value}")
    return value


def seed(text):
    """A seed or battle index: an integer in ``0..2**64-1`` (see :data:`SEED_LIMIT`)."""
    value = _integer(text)
    if not 0 <= value < SEED_LIMIT:
        raise argparse.ArgumentTypeError(f"must be in 0..2**64-1 (64 bits), got {value}")
    return value


def positive_minutes(text):
    """A finite number of minutes > 0, or an ``argparse`` error naming the value."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of minutes, got {text!r}") from None
    if not (value > 0 and math.isfinite(value)):
        raise argparse.ArgumentTypeError(f"must be a positive number of minutes, got {text}")
    return value


def share(text):
    """A share of the time: a number in ``(0, 1]``, or an ``argparse`` error naming it."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number in (0, 1], got {text!r}") from None
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"must be a share in (0, 1], got {text}")
    return value


def unit_float(kind, what):
    """An ``argparse`` type: a number in ``0..1``; errors say ``kind`` or ``what`` it must be."""

    def check(text):
        try:
            value = float(text)
        except ValueError:
            raise argparse.ArgumentTypeError(f"expected {kind} in 0..1, got {text!r}") from None
        if not 0 <= value <= 1:
            raise argparse.ArgumentTypeError(f"must be {what} in 0..1, got {text}")
        return value

    check.__name__ = "unit_float"
    return check


hit_slope = unit_float("a number", "a loss per cell")
"""A hit probability's loss per cell: a number in ``0..1``."""

probability = unit_float("a probability", "a probability")
"""A probability: a number in ``0..1``."""


def delay(text):
    """Seconds between ASCII frames: a number in ``0..MAX_DELAY``."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"expected a number of seconds, got {text!r}") from None
    if not 0 <= value <= MAX_DELAY:
        raise argparse.ArgumentTypeError(f"must be seconds in 0..{MAX_DELAY:g}, got {text}")
    return value


# option (as ``args`` holds it) -> (its name on the command line, lowest, highest)
RUN_BOUNDS = {
    "population": ("--population", 2, MAX_POPULATION),
    "generations": ("--generations", 1, MAX_GENERATIONS),
    "battles": ("--battles", 1, MAX_BATTLES),
    "elites": ("--elites", 0, MAX_POPULATION),
    "tournament": ("--tournament", 1, MAX_POPULATION),
    "islands": ("--islands", 1, MAX_POPULATION),
    "migrate_every": ("--migrate-every", 1, MAX_GENERATIONS),
    "retest": ("--retest", 0, MAX_VALIDATION_BATTLES),
    "checkpoint_every": ("--checkpoint-every", 1, MAX_GENERATIONS),
    "workers": ("--workers", 1, MAX_WORKERS),
    "screen_battles": ("--screen-battles", 1, MAX_VALIDATION_BATTLES),
    "finalists": ("--finalists", 1, MAX_POPULATION),
    "validation_battles": ("--validation-battles", 0, MAX_VALIDATION_BATTLES),
    "test_battles": ("--test-battles", 0, MAX_TEST_BATTLES),
    "seed": ("--seed", 0, SEED_LIMIT - 1),
    "test_seed": ("--test-seed", 0, SEED_LIMIT - 1),
}


def check_run_options(args):
    """Check a GP run's counts and seeds (:data:`RUN_BOUNDS`) before it starts.

    Raises ``ValueError`` naming the first option out of its range, with the range.
    """
    for attribute, (option, low, high) in RUN_BOUNDS.items():
        value = getattr(args, attribute, None)
        if value is None:
            continue
        if isinstance(value, bool) or not isinstance(value, int):
            raise ValueError(f"{option} must be an integer, got {value!r}")
        if not low <= value <= high:
            shown = "2**64-1" if high == SEED_LIMIT - 1 else str(high)
            raise ValueError(f"{option} must be in {low}..{shown}, got {value}")


def _one_line_error(parser, message):
    parser.exit(2, f"{parser.prog}: error: {message} (see --help)\n")


class OneLineParser(argparse.ArgumentParser):
    """An ``ArgumentParser`` whose usage errors are one line on stderr (exit status 2)."""

    def error(self, message):
        """Print ``PROG: error: MESSAGE (see --help)`` and exit with status 2."""
        _one_line_error(self, message)


def one_line_errors(parser):
    """Make an existing parser's usage errors one line, as :class:`OneLineParser`'s."""
    parser.error = lambda message: _one_line_error(parser, message)
    return parser
