"""Per-battle random streams (RULES section 11).

Every battle draws from its own SplitMix64 stream whose starting state is a
mix of the run's seed and the battle's index, so a battle replays exactly and
battles can be split across processes in any way. SplitMix64 was chosen
because it is a few integer operations on one 64-bit word: the numba kernel
(:mod:`soldier_deap.engine.kernels`) runs the very same arithmetic on
``uint64``, and this module is its readable statement.

Draws:

- ``next_u64``: the next 64-bit word of the stream.
- ``uniform``: ``(word >> 11) * 2**-53``, a float in [0, 1); a shot hits when
  ``uniform() < p``.
- ``below(n)``: ``((word >> 11) * n) >> 53``, an integer in ``0..n-1`` (n < 2**11),
  computed exactly in integers so both engines agree bit for bit.

The order of draws within a battle is fixed in ``docs/engine.md``.
"""

MASK = (1 << 64) - 1
GOLDEN = 0x9E3779B97F4A7C15
MIX1 = 0xBF58476D1CE4E5B9
MIX2 = 0x94D049BB133111EB
MAX_BELOW = 1 << 11


def mix64(z):
    """Return the SplitMix64 finaliser of the 64-bit integer ``z``."""
    z &= MASK
    z = ((z ^ (z >> 30)) * MIX1) & MASK
    z = ((z ^ (z >> 27)) * MIX2) & MASK
    return z ^ (z >> 31)


def battle_key(seed, battle):
    """Return the starting state of battle ``battle`` of a run seeded ``seed``.

    Both arguments are non-negative integers; the result is a 64-bit integer.
    """
    if seed < 0 or battle < 0:
        raise ValueError(f"seed and battle index must be >= 0, got seed={seed}, battle={battle}")
    return mix64(mix64(seed & MASK) + (battle & MASK))


class BattleStream:
    """The random stream of one battle: ``BattleStream(seed, battle)``."""

    __slots__ = ("state", "draws")

    def __init__(self, seed, battle):
        self.state = battle_key(seed, battle)
        self.draws = 0

    def next_u64(self):
        """Return the next 64-bit word (an ``int`` in ``0..2**64-1``)."""
        self.state = (self.state + GOLDEN) & MASK
        self.draws += 1
        return mix64(self.state)

    def uniform(self):
        """Return a float in [0, 1) with 53 random bits."""
        return (self.next_u64() >> 11) * (1.0 / (1 << 53))

    def below(self, n):
        """Return an integer in ``0..n-1``; ``n`` must be in ``1..2047``."""
        if not 0 < n < MAX_BELOW:
            raise ValueError(f"below(n) needs 0 < n < {MAX_BELOW}, got {n}")
        return ((self.next_u64() >> 11) * n) >> 53


TEST_FIRST_BATTLE = 1 << 40
"""First battle index of the test program. Evolution draws its battles from
indices below :data:`VALIDATION_FIRST_BATTLE`, so a behaviour is never tested
on a battle it trained on."""

VALIDATION_FIRST_BATTLE = 1 << 39
"""First battle index of the validation battles on which a run picks its
champion among its hall of fame: neither training nor test battles."""
