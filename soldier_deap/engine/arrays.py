"""The arrays the battle kernel takes, as named tuples (numba reads them by name).

:mod:`.play` builds a :class:`TableArrays` and a :class:`RuleNumbers` from an
arena and a rules object, :class:`~.pack.Pack` its :class:`ProgramArrays` and
:class:`SelectorArrays`; :mod:`.kernels` only reads them.
"""

from typing import NamedTuple

import numpy as np


class ProgramArrays(NamedTuple):
    """The kernel's programs (:meth:`~.pack.Pack.program_arrays`)."""

    code: np.ndarray  # int32 [M, 4] rows (op, a, b, c)
    consts: np.ndarray  # float64 [K]
    gene_entry: np.ndarray  # int64 [G], each gene's first row
    gene_start: np.ndarray  # int64 [I + 1], each individual's first gene


class SelectorArrays(NamedTuple):
    """The kernel's gene selectors (:meth:`~.pack.Pack.selector_arrays`, :mod:`.contexts`)."""

    kind: np.ndarray  # int64 [I], contexts.SELECT_*
    space: np.ndarray  # int64 [I], contexts.SPACE_*
    points: np.ndarray  # float64 [P], the context points, concatenated
    point_start: np.ndarray  # int64 [I]
    scales: np.ndarray  # float64 [S]
    scale_start: np.ndarray  # int64 [I]
    room_gene: np.ndarray  # int64 [R], the room selectors' cell -> gene tables
    room_start: np.ndarray  # int64 [I]


class TableArrays(NamedTuple):
    """The arena's look-up tables (:class:`~soldier_deap.arena.Arena`), and ``looks``."""

    cell_xy: np.ndarray
    sees: np.ndarray
    toward: np.ndarray
    wall_dist: np.ndarray
    ray_cell: np.ndarray
    step_to: np.ndarray
    next_step: np.ndarray
    safe_cell: np.ndarray
    sneak_step: np.ndarray
    sneak_hidden: np.ndarray
    hidden_start: np.ndarray
    hidden_cells: np.ndarray
    looks: np.ndarray  # bool [n, 8, n]: looks[b, f, g] = sees[f, g, b]


class RuleNumbers(NamedTuple):
    """The numbers of :class:`~soldier_deap.rules.Rules` the kernel plays by."""

    steps: int
    registers: int
    stack_size: int
    hit_base: float
    hit_slope: float
    hit_floor: float
    injured_factor: float
    moving_factor: float
