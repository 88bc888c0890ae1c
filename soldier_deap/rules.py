"""The rules object: every ``[param]`` number of RULES.md, with its default.

Everything else of the game is fixed (RULES.md); the numbers here are the ones
a user may change. A :class:`Rules` is immutable, validated when made, and
round-trips through a plain ``dict`` (for JSON run files):

>>> r = Rules(steps=50)
>>> Rules.from_dict(r.to_dict()) == r
True
>>> r.replace(hit_base=0.8).hit_base
0.8
"""

from __future__ import annotations

import dataclasses
import math
import numbers
from dataclasses import dataclass
from typing import Any

# Field name -> (low, high) inclusive bounds of the integer fields.
_INT_BOUNDS: dict[str, tuple[int, int | None]] = {
    "steps": (1, 10000),
    "registers": (4, 64),
    "stack_size": (1, 1024),
    "max_nodes": (6, None),
    "max_height": (1, None),
}

# Field name -> (low, high) inclusive bounds of the float fields (None: no bound).
_FLOAT_BOUNDS: dict[str, tuple[float, float | None]] = {
    "hit_base": (0.0, 1.0),
    "hit_slope": (0.0, None),
    "hit_floor": (0.0, 1.0),
    "injured_factor": (0.0, 1.0),
    "moving_factor": (0.0, 1.0),
}


@dataclass(frozen=True)
class Rules:
    """The parameters of the soldier game (RULES.md, every ``[param]``).

    Attributes:
        steps: Steps of a battle; a battle with both alive after it is a draw
            (RULES 5). ``int`` in 1..10000.
        registers: Registers ``R0..R{registers-1}`` of the good soldier; R0..R2
            are read-only (the enemy's last seen x, y, facing), so at least 4
            (RULES 4). ``int`` in 4..64.
        stack_size: Cells each of the IHB and IWG stacks holds; a push onto a
            full stack drops the oldest cell (RULES 4). ``int`` in 1..1024.
        hit_base: Hit probability at distance 0 (RULES 5). In [0, 1].
        hit_slope: Loss of hit probability per cell of distance. >= 0.
        hit_floor: Lowest hit probability, before the factors. In [0, 1].
        injured_factor: Factor on ``p`` when the shooter is injured. In [0, 1].
        moving_factor: Factor on ``p`` when the target is moving. In [0, 1].
        max_nodes: Most nodes of a program tree, as DEAP counts them (RULES 7).
            ``int`` >= 6 (the root and its five children).
        max_height: Greatest height of a program tree, the root at depth 0
            (RULES 7). ``int`` >= 1.

    Raises:
        ValueError: When made with a value out of range or of the wrong type;
            the message names the field and the value.
    """

    steps: int = 100
    registers: int = 8
    stack_size: int = 16
    hit_base: float = 0.9
    hit_slope: float = 0.04
    hit_floor: float = 0.1
    injured_factor: float = 0.6
    moving_factor: float = 0.6
    max_nodes: int = 2000
    max_height: int = 17

    def __post_init__(self) -> None:
        """Validate every field, and store the float fields as ``float``."""
        for name, (low, high) in _INT_BOUNDS.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Integral):
                raise ValueError(
                    f"Rules.{name} must be an int, got {value!r} ({type(value).__name__})"
                )
            if value < low or (high is not None and value > high):
                span = f">= {low}" if high is None else f"in {low}..{high}"
                raise ValueError(f"Rules.{name} must be {span}, got {value!r}")
            # Store a plain int (numpy integers are accepted, and converted).
            object.__setattr__(self, name, int(value))
        for name, (low, high) in _FLOAT_BOUNDS.items():
            value = getattr(self, name)
            if isinstance(value, bool) or not isinstance(value, numbers.Real):
                raise ValueError(
                    f"Rules.{name} must be a number, got {value!r} ({type(value).__name__})"
                )
            value = float(value)
            if not math.isfinite(value) or value < low or (high is not None and value > high):
                span = f">= {low}" if high is None else f"in [{low}, {high}]"
                raise ValueError(f"Rules.{name} must be a finite number {span}, got {value!r}")
            object.__setattr__(self, name, value)

    def hit_probability(self, distance: float, shooter_injured: bool, target_moving: bool) -> float:
        """Return the probability that a shot at a seen target hits (RULES 5).

        The floating-point operations are done in exactly this order, which
        the numba kernel repeats so that both engines agree bit for bit::

            p = max(hit_floor, hit_base - hit_slope * distance)
            if shooter_injured: p = p * injured_factor
            if target_moving:   p = p * moving_factor

        Args:
            distance: Euclidean distance between the two cells (``float``).
            shooter_injured: The shooter's health at the start of the step is
                injured.
            target_moving: The target's action this step is a legal move.

        Returns:
            The probability ``p`` (``float``); a shot hits when ``u < p``.
        """
        p = max(self.hit_floor, self.hit_base - self.hit_slope * distance)
        if shooter_injured:
            p = p * self.injured_factor
        if target_moving:
            p = p * self.moving_factor
        return p

    def to_dict(self) -> dict[str, Any]:
        """Return the fields as a plain, JSON-ready ``dict`` (name -> value)."""
        return {f.name: getattr(self, f.name) for f in dataclasses.fields(self)}

    @classmethod
    def from_dict(cls, d: dict[str, Any]) -> Rules:
        """Make rules from a ``dict`` like :meth:`to_dict` gives.

        Missing keys take their defaults.

        Raises:
            ValueError: On keys that name no field (all of them are named), or
                on an invalid value.
        """
        names = {f.name for f in dataclasses.fields(cls)}
        unknown = sorted(str(k) for k in d if k not in names)
        if unknown:
            raise ValueError(
                f"unknown Rules field(s): {', '.join(unknown)}; known: {', '.join(sorted(names))}"
            )
        return cls(**d)

    def replace(self, **changes: Any) -> Rules:
        """Return a copy with the given fields changed (validated again).

        Raises:
            ValueError: On a name that is no field, or an invalid value.
        """
        names = {f.name for f in dataclasses.fields(self)}
        unknown = sorted(k for k in changes if k not in names)
        if unknown:
            raise ValueError(f"unknown Rules field(s): {', '.join(unknown)}")
        return dataclasses.replace(self, **changes)


DEFAULT_RULES = Rules()
"""The rules of RULES.md as written."""
