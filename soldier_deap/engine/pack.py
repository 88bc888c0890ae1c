"""Lowered programs -> the concatenated arrays one kernel call plays, and their behaviours.

:func:`pack` joins many :class:`~soldier_deap.engine.lower.Lowered` programs (and
multi-gene individuals with their encoded selectors, :mod:`soldier_deap.contexts`)
into arrays with offsets and absolute addresses. :func:`distinct` groups the
individuals of a pack whose reachable code is the same, so that the engine plays
each behaviour once.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from soldier_deap import contexts
from soldier_deap.engine import jit
from soldier_deap.engine.arrays import ProgramArrays, SelectorArrays
from soldier_deap.engine.jit import njit
from soldier_deap.engine.lower import (
    ACT,
    ACT_CELL,
    ADDRESS_COLUMNS,
    ANDJ,
    CALL,
    CONST,
    CONST_COLUMNS,
    END,
    JF,
    JMP,
    JNC,
    JNGTZ,
    ORJ,
    RAND,
    RET,
)  # fmt: skip


@dataclass(frozen=True)
class Pack:
    """Many individuals (each one or more lowered genes and a selector) as kernel arrays.

    Attributes:
        code: ``int32 [M, 4]``, every gene's code, addresses absolute.
        consts: ``float64 [K]``, every gene's constants.
        gene_entry: ``int64 [G]``, the first row of each gene's code.
        gene_start: ``int64 [I + 1]``, genes of individual ``i`` are
            ``gene_start[i] .. gene_start[i + 1] - 1``.
        sel_kind, sel_space: ``int64 [I]``, ``contexts.SELECT_*`` and ``SPACE_*``.
        points, scales: ``float64``, the context points (``[genes, D]`` row-major)
            and scales ``[D]`` of each individual, concatenated.
        point_start, scale_start: ``int64 [I]``, offsets into them.
        room_gene: ``int64 [R]``, the room selectors' cell-to-gene tables, concatenated.
        room_start: ``int64 [I]``, offsets into it.
        genes: The :class:`~soldier_deap.engine.lower.Lowered` genes, flat, in order.
        value_depth: Value stack size that suffices for every gene.
    """

    code: np.ndarray
    consts: np.ndarray
    gene_entry: np.ndarray
    gene_start: np.ndarray
    sel_kind: np.ndarray
    sel_space: np.ndarray
    points: np.ndarray
    point_start: np.ndarray
    scales: np.ndarray
    scale_start: np.ndarray
    room_gene: np.ndarray
    room_start: np.ndarray
    genes: tuple
    value_depth: int

    def program_arrays(self):
        """The kernel's program tuple ``(code, consts, gene_entry, gene_start)``."""
        return ProgramArrays(self.code, self.consts, self.gene_entry, self.gene_start)

    def selector_arrays(self):
        """The kernel's selector tuple (see :mod:`.kernels`)."""
        return SelectorArrays(
            self.sel_kind, self.sel_space, self.points, self.point_start,
            self.scales, self.scale_start, self.room_gene, self.room_start,
        )  # fmt: skip

    def node_counts(self, row_counts):
        """Per-node evaluation counts from per-row execution counts.

        ``row_counts`` is ``int64 [M]``; returns a list (per individual) of lists
        (per gene) of ``int64 [len(tree)]`` arrays, in tree order.
        """
        out, g = [], 0
        for i in range(len(self.gene_start) - 1):
            genes = []
            for _ in range(self.gene_start[i + 1] - self.gene_start[i]):
                genes.append(row_counts[self.gene_entry[g] + self.genes[g].node_pc])
                g += 1
            out.append(genes)
        return out


@njit
def _relocate(code, bases, lengths, const_bases, address, constant):
    """Add each gene's base to its rows' address and constant operands, in place.

    ``code int32 [M, 4]``; ``bases``, ``lengths``, ``const_bases`` ``int64 [G]``;
    ``address``, ``constant`` ``bool [ops, 4]``.
    """
    row = 0
    for g in range(len(bases)):
        for _ in range(lengths[g]):
            op = code[row, 0]
            for col in range(1, 4):
                if address[op, col]:
                    code[row, col] += bases[g]
                elif constant[op, col]:
                    code[row, col] += const_bases[g]
            row += 1


def _dimensions(kind, space):
    if kind != contexts.SELECT_NEAREST:
        return 0
    return len(
        contexts.XY_DIMENSIONS if space == contexts.SPACE_XY else contexts.GENERIC_DIMENSIONS
    )


def pack(individuals, encoded_selectors):
    """Join individuals into one :class:`Pack`.

    ``individuals`` is a list of lists of :class:`~.lower.Lowered` (the genes of each);
    ``encoded_selectors`` a list, one per individual, of the tuples
    ``(kind, space, points [G, D], scales [D], room_gene int32 [n])`` that the
    selectors' ``encode(arena)`` (or ``contexts.encode_first``) return.
    Raises ``ValueError`` when a selector does not fit its genes.
    """
    genes = [g for ind in individuals for g in ind]
    lengths = np.array([len(g.code) for g in genes], dtype=np.int64)
    bases = np.concatenate([[0], np.cumsum(lengths)[:-1]]).astype(np.int64)
    const_lengths = np.array([len(g.consts) for g in genes], dtype=np.int64)
    const_bases = np.concatenate([[0], np.cumsum(const_lengths)[:-1]]).astype(np.int64)
    code = np.concatenate([g.code for g in genes]).astype(np.int32, copy=False)
    jit.kernel_call(_relocate, code, bases, lengths, const_bases, ADDRESS_COLUMNS, CONST_COLUMNS)
    if len(encoded_selectors) != len(individuals):
        raise ValueError(f"{len(encoded_selectors)} selectors for {len(individuals)} individuals")
    if all(len(ind) == 1 for ind in individuals) and all(
        sel[0] == contexts.SELECT_FIRST for sel in encoded_selectors
    ):  # single programs (GP): no selector data at all
        count, nothing = len(individuals), np.zeros(len(individuals), dtype=np.int64)
        return Pack(
            code=code,
            consts=np.concatenate([g.consts for g in genes]).astype(np.float64),
            gene_entry=bases,
            gene_start=np.arange(count + 1, dtype=np.int64),
            sel_kind=np.full(count, contexts.SELECT_FIRST, dtype=np.int64),
            sel_space=nothing,
            points=np.zeros(0, dtype=np.float64),
            point_start=nothing,
            scales=np.zeros(0, dtype=np.float64),
            scale_start=nothing,
            room_gene=np.zeros(0, dtype=np.int64),
            room_start=nothing,
            genes=tuple(genes),
            value_depth=max(g.value_depth for g in genes),
        )
    kinds, spaces, points, scales, rooms = [], [], [], [], []
    for ind, (kind, space, pts, scl, room) in zip(individuals, encoded_selectors, strict=True):
        count = len(ind)
        if count == 0:
            raise ValueError("an individual needs at least one gene")
        dims = _dimensions(kind, space)
        pts = np.asarray(pts, dtype=np.float64)
        scl = np.asarray(scl, dtype=np.float64)
        if kind == contexts.SELECT_NEAREST and (pts.shape != (count, dims) or scl.shape != (dims,)):
            raise ValueError(
                f"selector points {pts.shape} / scales {scl.shape} do not fit {count} genes "
                f"of a {dims}-dimensional space"
            )
        if kind == contexts.SELECT_ROOM and int(np.max(room)) >= count:
            raise ValueError(f"room selector needs {int(np.max(room)) + 1} genes, got {count}")
        if kind == contexts.SELECT_STAGE and count < len(contexts.STAGES):
            raise ValueError(f"stage selector needs {len(contexts.STAGES)} genes, got {count}")
        kinds.append(kind)
        spaces.append(space)
        points.append(pts.ravel() if kind == contexts.SELECT_NEAREST else np.zeros(0))
        scales.append(scl if kind == contexts.SELECT_NEAREST else np.zeros(0))
        rooms.append(
            np.asarray(room, np.int64) if kind == contexts.SELECT_ROOM else np.zeros(0, np.int64)
        )

    def starts(parts):
        return np.concatenate([[0], np.cumsum([len(p) for p in parts])[:-1]]).astype(np.int64)

    return Pack(
        code=code,
        consts=np.concatenate([g.consts for g in genes]).astype(np.float64),
        gene_entry=bases,
        gene_start=np.concatenate([[0], np.cumsum([len(i) for i in individuals])]).astype(np.int64),
        sel_kind=np.asarray(kinds, dtype=np.int64),
        sel_space=np.asarray(spaces, dtype=np.int64),
        points=np.concatenate(points).astype(np.float64),
        point_start=starts(points),
        scales=np.concatenate(scales).astype(np.float64),
        scale_start=starts(scales),
        room_gene=np.concatenate(rooms).astype(np.int64),
        room_start=starts(rooms),
        genes=tuple(genes),
        value_depth=max(g.value_depth for g in genes),
    )


# -- distinct behaviours: programs whose reachable code is the same play the same battles ----


@njit
def _behaviour_keys(code, consts, gene_entry, gene_start, sel_kind, address, canon, canon_start,
                    hashes):  # fmt: skip
    """Write each individual's reachable code, compacted, and a hash of it.

    Individual ``i`` (one gene, ``SELECT_FIRST``) has its rows reachable from its
    entry (following jumps, both ways of a branch, calls, stopping at action,
    ``END`` and ``RET`` rows) renumbered in order, address operands renumbered
    alike and ``CONST`` operands replaced by the constant's bits: rows
    ``canon[canon_start[i]:canon_start[i + 1]]`` (``int64 [., 4]``). Two
    individuals with equal such rows play every battle alike. ``hashes
    int64 [I]`` mixes them; other individuals get ``canon_start[i + 1] ==
    canon_start[i]`` and are never merged. ``address bool [ops, 4]`` marks the
    operand columns that hold addresses.
    """
    rows = code.shape[0]
    most = 1  # the longest gene's rows: scratch arrays indexed from its entry
    for g in range(len(gene_entry)):
        most = max(most, (gene_entry[g + 1] if g + 1 < len(gene_entry) else rows) - gene_entry[g])
    mark = np.zeros(most, dtype=np.int64)
    newidx = np.zeros(most, dtype=np.int64)
    todo = np.zeros(2 * most + 2, dtype=np.int64)
    fbits = np.zeros(1, dtype=np.float64)
    ibits = fbits.view(np.int64)
    pos = 0
    for i in range(len(gene_start) - 1):
        canon_start[i] = pos
        g = gene_start[i]
        if gene_start[i + 1] - g != 1 or sel_kind[i] != contexts.SELECT_FIRST:
            hashes[i] = -1 - i
            continue
        begin = gene_entry[g]
        end = gene_entry[g + 1] if g + 1 < len(gene_entry) else rows
        stamp = i + 1
        todo[0] = begin
        top = 1
        while top > 0:
            top -= 1
            pc = todo[top]
            while mark[pc - begin] != stamp:
                mark[pc - begin] = stamp
                op = code[pc, 0]
                if op == ACT or op == ACT_CELL or op == END or op == RET:
                    break
                if op == JMP:
                    pc = code[pc, 1]
                    continue
                if op == JNC:
                    todo[top] = code[pc, 3]
                    top += 1
                elif op == JNGTZ or op == JF or op == ANDJ or op == ORJ or op == CALL:
                    todo[top] = code[pc, 1]
                    top += 1
                elif op == RAND:
                    todo[top] = code[pc, 2]
                    top += 1
                    if code[pc, 1] == 3:
                        todo[top] = code[pc, 3]
                        top += 1
                pc += 1
        k = 0
        for r in range(begin, end):
            if mark[r - begin] == stamp:
                newidx[r - begin] = k
                k += 1
        h = np.uint64(0xCBF29CE484222325) ^ np.uint64(k)
        for r in range(begin, end):
            if mark[r - begin] != stamp:
                continue
            op = code[r, 0]
            canon[pos, 0] = op
            for col in range(1, 4):
                v = np.int64(code[r, col])
                if address[op, col]:
                    v = newidx[v - begin]
                elif op == CONST and col == 1:
                    fbits[0] = consts[v]
                    v = ibits[0]
                canon[pos, col] = v
            for col in range(4):
                v = canon[pos, col]
                for half in (v & 0xFFFFFFFF, (v >> 32) & 0xFFFFFFFF):
                    h = (h ^ np.uint64(half)) * np.uint64(0x100000001B3)
                    h = h ^ (h >> np.uint64(29))
            pos += 1
        hashes[i] = np.int64(h >> np.uint64(1))
    canon_start[len(gene_start) - 1] = pos


def distinct(packed):
    """Group the individuals of a :class:`Pack` that play every battle alike.

    Returns ``(who, inverse)``: ``who int64 [R]``, the first individual of each
    group, in order; ``inverse int64 [I]``, each individual's group. Programs
    are alike when their reachable code is (see :func:`_behaviour_keys`): equal
    trees, and trees that differ only where no run ever goes (an ADF body no
    one calls, what follows an action). Equal hashes are confirmed row by row.
    """
    individuals = len(packed.gene_start) - 1
    canon = np.empty((len(packed.code), 4), dtype=np.int64)
    canon_start = np.zeros(individuals + 1, dtype=np.int64)
    hashes = np.zeros(individuals, dtype=np.int64)
    jit.kernel_call(_behaviour_keys, packed.code, packed.consts, packed.gene_entry,
                    packed.gene_start, packed.sel_kind, ADDRESS_COLUMNS, canon, canon_start,
                    hashes)  # fmt: skip
    _, first, group = np.unique(hashes, return_index=True, return_inverse=True)
    rep = first[group.ravel()]  # the first individual of the same hash
    dup = np.flatnonzero(rep != np.arange(individuals))
    if len(dup):  # confirm row by row; a collision of hashes is a group of its own
        begin, mine = canon_start[dup], canon_start[dup + 1] - canon_start[dup]
        theirs = canon_start[rep[dup] + 1] - canon_start[rep[dup]]
        same = mine == theirs
        rows = mine.copy()
        rows[~same] = 0
        at = np.cumsum(rows) - rows
        i_rows = np.repeat(begin, rows) + np.arange(rows.sum()) - np.repeat(at, rows)
        r_rows = i_rows - np.repeat(begin - canon_start[rep[dup]], rows)
        differs = np.any(canon[i_rows] != canon[r_rows], axis=1).astype(np.int8)
        if len(differs):
            some = rows > 0
            same[some] &= np.maximum.reduceat(differs, at[some]) == 0
        seen = {}  # what a collision leaves: grouped exactly, by their rows
        for i in dup[~same].tolist():
            key = canon[canon_start[i] : canon_start[i + 1]].tobytes()
            rep[i] = seen.setdefault(key, i)
    who = np.flatnonzero(rep == np.arange(individuals))
    slot = np.zeros(individuals, dtype=np.int64)
    slot[who] = np.arange(len(who))
    return who.astype(np.int64), slot[rep]
