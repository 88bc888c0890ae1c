"""Genes and contexts of contextual GP (the paper's CGP), independent of any run.

A *gene* is a context and a behaviour tree; a contextual individual is a list
of genes. A :class:`ContextSpec` says what a gene's context is:

- ``nearest`` in a measurement space (``xy`` or ``generic``, :mod:`soldier_deap.contexts`):
  each gene has a point; at each step the gene with the nearest point runs.
  These points may evolve (automatic contexts) or stay fixed.
- ``rooms``: one gene per room letter of the map (then one for cells in no room).
- ``stages``: one gene per stage of :data:`soldier_deap.contexts.STAGES`.

The helpers here draw from the ``random.Random``-like ``rng`` they are given
(DEAP-style operators pass the global ``random`` module, which the algorithm
seeds from the run's own state).
"""

import math
from dataclasses import dataclass

import numpy as np

from soldier_deap import contexts
from soldier_deap.rules import DEFAULT_RULES

CONTEXT_KINDS = ("nearest", "rooms", "stages")
DISCRETE = "discrete"
CONTINUOUS = "continuous"
BOOLEAN = "boolean"


class Gene:
    """A context point (a list of floats, or ``None`` for rooms and stages) and a tree."""

    __slots__ = ("point", "tree")

    def __init__(self, point, tree):
        self.point = None if point is None else [float(v) for v in point]
        self.tree = tree

    def __repr__(self):
        return f"Gene({self.point!r}, {str(self.tree)!r})"

    def __eq__(self, other):
        if not isinstance(other, Gene):
            return NotImplemented
        # Trees compare by their text: node objects of two equal primitive sets differ.
        return self.point == other.point and str(self.tree) == str(other.tree)


@dataclass(frozen=True)
class ContextSpec:
    """The kind of context of a contextual individual's genes.

    ``kind`` is one of :data:`CONTEXT_KINDS`; ``space`` (``xy`` or ``generic``)
    is needed for ``nearest``.
    """

    kind: str
    space: str | None = None

    def __post_init__(self):
        """Validate the kind and the space; errors name the value."""
        if self.kind not in CONTEXT_KINDS:
            raise ValueError(
                f"unknown context kind {self.kind!r}; known: {', '.join(CONTEXT_KINDS)}"
            )
        if self.kind == "nearest" and self.space not in contexts.SPACES:
            raise ValueError(f"nearest contexts need a space xy or generic, got {self.space!r}")
        if self.kind != "nearest" and self.space is not None:
            raise ValueError(f"{self.kind} contexts take no space, got {self.space!r}")

    @property
    def has_points(self):
        """Whether genes carry context points (``nearest``)."""
        return self.kind == "nearest"

    def dimensions(self):
        """Names of the measurement dimensions (empty for rooms and stages)."""
        return contexts.SPACES[self.space][1] if self.has_points else ()

    def dimension_kinds(self):
        """Per dimension: ``discrete``, ``continuous`` or ``boolean``."""
        out = []
        for name in self.dimensions():
            if name in contexts.BOOLEAN_DIMENSIONS:
                out.append(BOOLEAN)
            elif name == "enemy_distance":
                out.append(CONTINUOUS)
            else:
                out.append(DISCRETE)
        return tuple(out)

    def labels(self, arena):
        """Names of the fixed genes of ``rooms`` (letters, ``.``) or ``stages``."""
        if self.kind == "stages":
            return contexts.STAGES
        if self.kind == "rooms":
            letters = [chr(ord("A") + r - 1) for r in sorted({int(r) for r in arena.room_of if r})]
            if (np.asarray(arena.room_of) == 0).any():
                letters.append(".")
            return tuple(letters)
        raise ValueError("nearest contexts have points, not labels")

    def selector(self, genes, arena, rules=DEFAULT_RULES):
        """Return the engine selector choosing among ``genes`` on ``arena``."""
        if self.kind == "stages":
            _check_count(genes, len(contexts.STAGES), "stages")
            return contexts.StageSelector()
        if self.kind == "rooms":
            selector = contexts.RoomSelector.for_arena(arena)
            _check_count(genes, selector.genes, f"rooms of map {arena.map.name!r}")
            return selector
        points = np.array([g.point for g in genes], dtype=np.float64)
        if points.shape != (len(genes), len(self.dimensions())):
            raise ValueError(
                f"{self.space} context points need {len(self.dimensions())} values each"
            )
        return contexts.NearestPoint(self.space, points, contexts.space_scales(self.space, rules))

    def to_text(self):
        """The ``# context:`` line of behaviour files."""
        return f"nearest {self.space}" if self.has_points else self.kind

    @classmethod
    def from_text(cls, text):
        """Parse ``nearest xy``, ``nearest generic``, ``rooms`` or ``stages``."""
        words = text.split()
        if len(words) == 2 and words[0] == "nearest":
            return cls("nearest", words[1])
        if len(words) == 1:
            return cls(words[0])
        raise ValueError(f"unknown context {text!r} (nearest xy, nearest generic, rooms, stages)")


def _check_count(genes, expected, what):
    if len(genes) != expected:
        raise ValueError(f"{len(genes)} genes, but there are {expected} {what}: one gene each")


def random_point(spec, rng, rules=DEFAULT_RULES):
    """A uniformly random context point of ``spec``'s space (list of floats)."""
    low, high = contexts.space_bounds(spec.space, rules)
    point = []
    for lo, hi, kind in zip(low, high, spec.dimension_kinds(), strict=True):
        if kind == CONTINUOUS:
            point.append(float(rng.uniform(lo, hi)))  # plain floats: they are written out
        else:
            point.append(float(rng.randint(int(lo), int(hi))))
    return point


def _round(value):
    return float(math.floor(value + 0.5))


def midpoint(a, b, spec, rng):
    """The midpoint of two context points (RULES / the paper's context crossover).

    Continuous dimensions take the mean; discrete ones the mean rounded to the
    nearest whole value (halves up); boolean ones keep a shared value, and take
    a coin flip where the two differ.
    """
    out = []
    for x, y, kind in zip(a, b, spec.dimension_kinds(), strict=True):
        if kind == CONTINUOUS:
            out.append(float((x + y) / 2.0))
        elif kind == DISCRETE:
            out.append(_round((x + y) / 2.0))
        else:
            out.append(x if x == y else float(rng.random() < 0.5))
    return out


def nudge(point, spec, rng, step=0.1, flip=0.1, rules=DEFAULT_RULES):
    """Move a context point a small distance in a random direction; return the new point.

    The direction is uniform on the sphere of the scaled space; ``step`` is the
    length of the move in scaled units (1.0 = a dimension's whole range). The
    result is clamped to the bounds and rounded in discrete dimensions; each
    boolean dimension flips with probability ``flip``.
    """
    low, high = contexts.space_bounds(spec.space, rules)
    kinds = spec.dimension_kinds()
    direction = [rng.gauss(0.0, 1.0) for _ in kinds]
    norm = math.sqrt(sum(d * d for d in direction)) or 1.0
    out = []
    for i, kind in enumerate(kinds):
        if kind == BOOLEAN:
            out.append(1.0 - point[i] if rng.random() < flip else point[i])
            continue
        value = point[i] + step * (high[i] - low[i]) * direction[i] / norm
        value = float(min(max(value, low[i]), high[i]))  # a plain float, not numpy's
        out.append(_round(value) if kind == DISCRETE else value)
    return out
