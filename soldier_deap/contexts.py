"""Contexts: measurement spaces and the selectors that pick a gene each step (RULES 9).

A contextual individual is a list of genes, each a program with a context. At
the start of each run of its program (after the good soldier's first look of
the step), a selector picks the gene to run:

- :class:`NearestPoint`: the gene whose context point is nearest to the
  soldier's measurement in a space (``xy`` or ``generic``), by the sum of
  scaled absolute differences; ties go to the gene listed first.
- :class:`RoomSelector`: one gene per room letter of the map, in letter order
  (plus one last gene for floor cells outside every room, if the map has any).
- :class:`StageSelector`: one gene per stage of :data:`STAGES`.

Each selector is a function of a reference :class:`~soldier_deap.engine.reference.Battle`
and also encodes itself as arrays for the fast engine (:meth:`encode`); both
compute the same numbers in the same order, so they pick the same gene.
"""

from dataclasses import dataclass

import numpy as np

from soldier_deap import codes

SELECT_FIRST = 0
SELECT_NEAREST = 1
SELECT_ROOM = 2
SELECT_STAGE = 3
"""Selector kinds as the fast engine knows them."""

XY_DIMENSIONS = ("x", "y")
GENERIC_DIMENSIONS = (
    "x",
    "y",
    "facing",
    "hurt",
    "sees",
    "has_seen",
    "has_hurt",
    "see_each_other",
    "heard_recently",
    "enemy_distance",
    *(f"wall_{r}" for r in range(8)),
    "ihb_size",
    "iwg_size",
)
BOOLEAN_DIMENSIONS = frozenset(
    ("hurt", "sees", "has_seen", "has_hurt", "see_each_other", "heard_recently")
)

SPACE_XY = 0
SPACE_GENERIC = 1
SPACES = {"xy": (SPACE_XY, XY_DIMENSIONS), "generic": (SPACE_GENERIC, GENERIC_DIMENSIONS)}

STAGES = ("normal", "favourable", "panic", "retreated", "search")
"""The manual stage contexts, in the order they are decided (RULES 9)."""


def space_bounds(space, rules):
    """Return ``(low, high)`` float64 arrays [D] of a space's dimensions under ``rules``."""
    dims = SPACES[space][1]
    low = np.zeros(len(dims))
    high = np.ones(len(dims))
    for i, name in enumerate(dims):
        if name in ("x", "y"):
            low[i], high[i] = 1, codes.SIZE - 2
        elif name == "facing":
            low[i], high[i] = 1, 8
        elif name == "enemy_distance":
            high[i] = np.hypot(codes.SIZE - 3, codes.SIZE - 3)
        elif name.startswith("wall_"):
            high[i] = codes.SIZE - 3
        elif name.endswith("_size"):
            high[i] = rules.stack_size
    return low, high


def space_scales(space, rules):
    """Return the float64 [D] scales of a space: 1 / range, so each dimension weighs alike."""
    low, high = space_bounds(space, rules)
    return 1.0 / (high - low)


def heard_recently(battle):
    """Whether the good soldier heard the enemy shoot in the last 5 steps."""
    heard = battle.good.heard_step
    return heard is not None and battle.t - heard <= codes.RECENT_STEPS


def measure(battle, space):
    """Return the good soldier's measurement in ``space`` as a list of floats."""
    good = battle.good
    x, y = battle.good_xy()
    if space == "xy":
        return [float(x), float(y)]
    sees = battle.good_sees()
    enemy = 0.0
    if good.seen:
        enemy = battle.arena.distance(good.cell, good.enemy_cell)
    return [
        float(x),
        float(y),
        float(good.facing),
        float(good.health == codes.INJURED),
        float(sees),
        float(good.seen),
        float(good.hurt_it),
        float(sees and battle.bad_sees()),
        float(heard_recently(battle)),
        enemy,
        *(float(battle.wall_distance(r)) for r in range(8)),
        float(len(good.ihb)),
        float(len(good.iwg)),
    ]


def nearest(points, scales, m):
    """Index of the row of ``points`` [G, D] nearest ``m`` [D]; ties to the first.

    The distance is ``sum_d |m[d] - points[g, d]| * scales[d]``, summed in order of d.
    """
    best, best_index = 0.0, 0
    for g in range(len(points)):
        total = 0.0
        for d in range(len(m)):
            total += abs(m[d] - points[g][d]) * scales[d]
        if g == 0 or total < best:
            best, best_index = total, g
    return best_index


def stage(battle):
    """Index in :data:`STAGES` of the good soldier's stage now."""
    sees = battle.good_sees()
    if sees and battle.bad_sees():
        return 0
    if sees:
        return 1
    recent = heard_recently(battle)
    if recent:
        return 2
    if battle.good.seen:
        return 3
    return 4


@dataclass(frozen=True)
class NearestPoint:
    """Pick the gene with the nearest context point in ``space`` (``xy`` or ``generic``).

    ``points`` is float64 [G, D]; ``scales`` float64 [D] (default :func:`space_scales`).
    """

    space: str
    points: np.ndarray
    scales: np.ndarray

    def __call__(self, battle):
        """Return the gene index for the battle's current state."""
        return nearest(self.points, self.scales, measure(battle, self.space))

    def encode(self, arena):
        """Return the fast engine's selector arrays (see :func:`encode_first`)."""
        kind, _ = SPACES[self.space]
        points = np.ascontiguousarray(self.points, dtype=np.float64)
        scales = np.ascontiguousarray(self.scales, dtype=np.float64)
        return SELECT_NEAREST, kind, points, scales, np.zeros(arena.n, np.int32)


@dataclass(frozen=True)
class RoomSelector:
    """One gene per room letter of the map, in letter order, then one for no room."""

    room_gene: np.ndarray  # int32 [n cells]: the gene of each cell

    @classmethod
    def for_arena(cls, arena):
        """Build the selector of ``arena``'s rooms."""
        letters = sorted({int(r) for r in arena.room_of if r})
        gene_of_room = {room: g for g, room in enumerate(letters)}
        outside = len(letters)
        genes = [gene_of_room.get(int(r), outside) for r in arena.room_of]
        return cls(np.asarray(genes, dtype=np.int32))

    @property
    def genes(self):
        """Number of genes this selector chooses among."""
        return int(self.room_gene.max()) + 1

    def __call__(self, battle):
        """Return the gene of the room the good soldier stands in."""
        return int(self.room_gene[battle.good.cell])

    def encode(self, arena):
        """Return the fast engine's selector arrays."""
        return SELECT_ROOM, 0, np.zeros((1, 1)), np.zeros(1), self.room_gene


@dataclass(frozen=True)
class StageSelector:
    """One gene per stage of :data:`STAGES`."""

    genes: int = len(STAGES)

    def __call__(self, battle):
        """Return the gene of the good soldier's stage."""
        return stage(battle)

    def encode(self, arena):
        """Return the fast engine's selector arrays."""
        return SELECT_STAGE, 0, np.zeros((1, 1)), np.zeros(1), np.zeros(arena.n, np.int32)


def encode_first(arena):
    """Selector arrays for a single program: ``(kind, space, points, scales, room_gene)``.

    ``kind`` int (SELECT_*), ``space`` int (SPACE_*), ``points`` float64 [G, D],
    ``scales`` float64 [D], ``room_gene`` int32 [n cells].
    """
    return SELECT_FIRST, 0, np.zeros((1, 1)), np.zeros(1), np.zeros(arena.n, np.int32)
