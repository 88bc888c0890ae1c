"""Battle records (RULES section 8): one battle, and many battles as arrays.

:class:`BattleRecord` is one battle as the readable reference engine reports
it; :class:`Outcomes` holds the same fields for ``N`` battles as numpy arrays,
as the numba engine returns them, and converts both ways. Two engines playing
the same battles are compared with :meth:`Outcomes.equal_battles`.
"""

from __future__ import annotations

from collections.abc import Iterable, Sequence
from dataclasses import dataclass
from typing import Any

import numpy as np

# Field name -> dtype of the arrays of an Outcomes, in field order.
OUTCOME_DTYPES: dict[str, type] = {
    "found": np.bool_,
    "hits_given": np.int8,
    "hits_taken": np.int8,
    "win": np.bool_,
    "loss": np.bool_,
    "steps": np.int16,
    "cells": np.int16,
    "unseen_shot": np.int16,
    "battle": np.int64,
}
"""The array fields of :class:`Outcomes` and their dtypes."""


@dataclass
class BattleRecord:
    """The record of one battle (RULES 8).

    Attributes:
        battle: The battle's index (it fixes the battle's random stream).
        found: The good soldier saw the enemy at one of the moments it looks.
        hits_given: Hits the good soldier gave (0..2).
        hits_taken: Hits the good soldier took (0..2).
        win: The bad soldier died.
        loss: The good soldier died (both may hold: both died in one step).
        steps: The step the battle ended; ``rules.steps`` for a draw.
        cells: Distinct cells the good soldier stood on, its first included.
        unseen_shot: How the fight opened: if the first aimed shot of the battle
            was the good soldier's and the enemy did not shoot in that step (it
            did not see the good soldier: a free shot), the squared distance
            between their cells at the start of that step (an integer, so both
            engines give the same number); else (the enemy shot first or in the
            same step, or no aimed shot at all) -1.
        trajectory: Optional replay data of the engine that made the record
            (the engine defines its items); ``None`` when not kept.
    """

    battle: int
    found: bool
    hits_given: int
    hits_taken: int
    win: bool
    loss: bool
    steps: int
    cells: int
    unseen_shot: int = -1
    trajectory: list | None = None

    @property
    def draw(self) -> bool:
        """Whether the battle was a draw (neither died)."""
        return not self.win and not self.loss

    @property
    def perfect(self) -> bool:
        """Whether the battle was a perfect win (a win without being hit)."""
        return self.win and self.hits_taken == 0

    def to_dict(self) -> dict[str, Any]:
        """Return the record as a JSON-ready ``dict`` (``trajectory`` left out)."""
        return {
            "battle": int(self.battle),
            "found": bool(self.found),
            "hits_given": int(self.hits_given),
            "hits_taken": int(self.hits_taken),
            "win": bool(self.win),
            "loss": bool(self.loss),
            "steps": int(self.steps),
            "cells": int(self.cells),
            "unseen_shot": int(self.unseen_shot),
        }


@dataclass(eq=False)
class Outcomes:
    """The records of ``N`` battles as arrays (RULES 8).

    Every array is one-dimensional of length ``N``; they are converted to the
    dtypes below when the object is made (values that do not fit raise).

    Attributes:
        found: ``bool[N]``.
        hits_given: ``int8[N]``, 0..2.
        hits_taken: ``int8[N]``, 0..2.
        win: ``bool[N]``.
        loss: ``bool[N]``.
        steps: ``int16[N]``, the step each battle ended (``rules.steps`` for a
            draw).
        cells: ``int16[N]``, distinct cells stood on, the first included.
        unseen_shot: ``int16[N]``, :attr:`BattleRecord.unseen_shot` (-1: the
            fight did not open with a free shot); ``None`` when made means -1
            for every battle.
        battle: ``int64[N]``, each battle's index; ``None`` when made means
            ``0..N-1`` (positions).

    ``==`` is identity; compare contents with :meth:`equal_battles`.
    """

    found: np.ndarray
    hits_given: np.ndarray
    hits_taken: np.ndarray
    win: np.ndarray
    loss: np.ndarray
    steps: np.ndarray
    cells: np.ndarray
    unseen_shot: np.ndarray | None = None
    battle: np.ndarray | None = None

    def __post_init__(self) -> None:
        """Convert the arrays to their dtypes and check their shapes."""
        if self.battle is None:
            self.battle = np.arange(np.shape(self.found)[0] if np.ndim(self.found) else 0)
        if self.unseen_shot is None:
            self.unseen_shot = np.full(np.shape(self.found)[0] if np.ndim(self.found) else 0, -1)
        n = None
        for name, dtype in OUTCOME_DTYPES.items():
            value = np.asarray(getattr(self, name))
            if value.ndim != 1:
                raise ValueError(
                    f"Outcomes.{name} must be one-dimensional, got shape {value.shape}"
                )
            if n is None:
                n = value.shape[0]
            elif value.shape[0] != n:
                raise ValueError(
                    f"Outcomes.{name} has length {value.shape[0]}, expected {n} like 'found'"
                )
            if value.dtype != dtype:
                if np.issubdtype(dtype, np.integer):
                    info = np.iinfo(dtype)
                    if value.size and (value.min() < info.min or value.max() > info.max):
                        raise ValueError(
                            f"Outcomes.{name} has values outside {np.dtype(dtype).name}: "
                            f"{value.min()}..{value.max()}"
                        )
                value = value.astype(dtype)
            setattr(self, name, value)

    def __len__(self) -> int:
        """Return the number of battles ``N``."""
        return int(self.found.shape[0])

    def __getitem__(self, index: Any) -> Outcomes | BattleRecord:
        """Select battles.

        Args:
            index: A slice, an integer index array or a boolean mask of length
                ``N`` (as numpy takes them), or a single integer.

        Returns:
            An :class:`Outcomes` of the selected battles (their ``battle``
            indices kept), or a :class:`BattleRecord` for a single integer.
        """
        if isinstance(index, (int, np.integer)) and not isinstance(index, bool):
            return self.record(int(index))
        return Outcomes(**{name: getattr(self, name)[index] for name in OUTCOME_DTYPES})

    def record(self, i: int) -> BattleRecord:
        """Return battle at position ``i`` as a :class:`BattleRecord`."""
        return BattleRecord(
            battle=int(self.battle[i]),
            found=bool(self.found[i]),
            hits_given=int(self.hits_given[i]),
            hits_taken=int(self.hits_taken[i]),
            win=bool(self.win[i]),
            loss=bool(self.loss[i]),
            steps=int(self.steps[i]),
            cells=int(self.cells[i]),
            unseen_shot=int(self.unseen_shot[i]),
        )

    @property
    def draw(self) -> np.ndarray:
        """``bool[N]``: neither soldier died."""
        return ~self.win & ~self.loss

    @property
    def perfect(self) -> np.ndarray:
        """``bool[N]``: a win without being hit."""
        return self.win & (self.hits_taken == 0)

    @classmethod
    def empty(cls) -> Outcomes:
        """Return outcomes of no battles (``N = 0``)."""
        return cls(**{name: np.zeros(0, dtype) for name, dtype in OUTCOME_DTYPES.items()})

    @classmethod
    def from_records(cls, records: Iterable[BattleRecord]) -> Outcomes:
        """Make outcomes from battle records, in their order (trajectories dropped)."""
        records = list(records)
        if not records:
            return cls.empty()
        return cls(
            **{name: np.array([getattr(r, name) for r in records]) for name in OUTCOME_DTYPES}
        )

    @classmethod
    def concatenate(cls, parts: Sequence[Outcomes]) -> Outcomes:
        """Join outcomes end to end, in order; no parts gives empty outcomes."""
        parts = list(parts)
        if not parts:
            return cls.empty()
        return cls(
            **{name: np.concatenate([getattr(p, name) for p in parts]) for name in OUTCOME_DTYPES}
        )

    def to_records(self) -> list[BattleRecord]:
        """Return a :class:`BattleRecord` for each battle (``trajectory`` None).

        Each record's ``battle`` is the ``battle`` array's value (positions
        ``0..N-1`` unless battle indices were given).
        """
        return [self.record(i) for i in range(len(self))]

    def equal_battles(self, other: Outcomes) -> list[int]:
        """Return the positions of the battles where the two outcomes differ.

        Every field is compared, ``battle`` included; an empty list means the
        two are equal battle by battle (as two engines must be).

        Raises:
            ValueError: If the two have different lengths.
        """
        if len(self) != len(other):
            raise ValueError(f"cannot compare outcomes of {len(self)} and {len(other)} battles")
        differ = np.zeros(len(self), dtype=bool)
        for name in OUTCOME_DTYPES:
            differ |= getattr(self, name) != getattr(other, name)
        return [int(i) for i in np.flatnonzero(differ)]

    def to_dict(self) -> dict[str, list]:
        """Return the arrays as JSON-ready lists (field name -> list)."""
        return {name: getattr(self, name).tolist() for name in OUTCOME_DTYPES}
