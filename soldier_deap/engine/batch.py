"""Batch lowering: a population of DEAP trees to bytecode in one pass (:func:`lower_many`).

:func:`lower_many` gives exactly what :func:`soldier_deap.engine.lower.lower`
gives, tree by tree, at a small fraction of the cost: Python only reads each
node's name (and a constant's value), a per-name table built from
:mod:`.lower`'s tables turns names into small integers, and :func:`_lower_batch`
(numba) restates :class:`~.lower._Lowerer` as a loop over an explicit stack of
frames. A tree it refuses is lowered again by ``lower``, which raises the error
it would raise.
"""

from __future__ import annotations

from itertools import chain
from operator import attrgetter

import numpy as np

from soldier_deap.engine.jit import njit
from soldier_deap.engine.lower import (
    CALL,
    COND,
    CONST,
    END,
    JF,
    JMP,
    JNC,
    JNGTZ,
    LOWERING,
    MAX,
    RAND,
    RECALL,
    RET,
    STORE,
    WALLD,
    Lowered,
    lower,
)  # fmt: skip
from soldier_deap.programs import sets

(
    K_UNKNOWN, K_CONST, K_PARAM, K_LEAF, K_COND, K_ADF, K_BIN, K_BRANCH, K_BRANCH_T,
    K_IF, K_IFGTZ, K_DO, K_STORE, K_RECALL, K_WALLD, K_TARGET, K_XYGT, K_UNARY, K_ANDOR,
    K_RETURN,
) = range(20)  # fmt: skip


_KINDS = {
    "leaf": K_LEAF, "cond": K_COND, "adf": K_ADF, "bin": K_BIN, "branch": K_BRANCH,
    "branch_t": K_BRANCH_T, "if": K_IF, "ifgtz": K_IFGTZ, "do": K_DO, "store": K_STORE,
    "recall": K_RECALL, "walld": K_WALLD, "target": K_TARGET, "xygt": K_XYGT,
    "unary": K_UNARY, "andor": K_ANDOR, "return": K_RETURN,
}  # fmt: skip
"""The node table's shapes -> this loop's kinds."""


def _name_table():
    """``{name: (kind, op, a)}`` of every node name the lowering knows (the node table's)."""
    table = {sets.CONSTANT: (K_CONST, CONST, 0)}
    for name, (shape, op, operand) in LOWERING.items():
        table[name] = (_KINDS[shape], op, operand)
    return table


_NAME = attrgetter("name")
_ENTRIES = [(K_UNKNOWN, 0, 0)]
_CODES = {}
"""Node name -> row of ``_ENTRIES``; parameters are named by their digits."""
for _name, _entry in _name_table().items():
    _CODES[_name] = len(_ENTRIES)
    _ENTRIES.append(_entry)
_TABLE_ARRAYS = [0, None]  # (entries seen, int64 [E, 3]) rebuilt when parameters were added


def _add_names(names):
    """Give every name of ``names`` that has no code one: a parameter's, or unknown (0)."""
    for name in set(names) - _CODES.keys():
        if name.isdigit():
            _ENTRIES.append((K_PARAM, 0, int(name)))
            _CODES[name] = len(_ENTRIES) - 1
        else:
            _CODES[name] = 0


_add_names([str(v) for v in range(64)])


def _entry_array():
    if _TABLE_ARRAYS[0] != len(_ENTRIES):
        _TABLE_ARRAYS[:] = [len(_ENTRIES), np.array(_ENTRIES, dtype=np.int64).reshape(-1, 3)]
    return _TABLE_ARRAYS[1]


def lower_many(trees, registers=8):
    """Lower many program trees at once; equal to ``[lower(t, registers) for t in trees]``.

    Each tree is read once (its nodes' names, its constants' values); the
    bytecode is built by a numba loop. A node is known by its name, as
    :func:`lower` knows it, so the trees must be made of the soldier sets'
    nodes. Raises the ``ValueError`` :func:`lower` raises for a tree that is no
    soldier program. Returns a list of :class:`Lowered`.
    """
    trees = list(trees)
    if not trees:
        return []
    for tree in trees:
        if not tree or tree[0].name != "RETURN" or tree[0].arity != 5:
            lower(tree, registers)  # raises
    nodes = list(chain.from_iterable(trees))
    names = list(map(_NAME, nodes))
    try:
        codes = np.fromiter(map(_CODES.__getitem__, names), dtype=np.int64, count=len(names))
    except KeyError:
        _add_names(names)
        codes = np.fromiter(map(_CODES.__getitem__, names), dtype=np.int64, count=len(names))
    table = _entry_array()
    lengths = np.fromiter(map(len, trees), dtype=np.int64, count=len(trees))
    tree_start = np.zeros(len(trees) + 1, dtype=np.int64)
    np.cumsum(lengths, out=tree_start[1:])
    bound_start = np.zeros(len(trees) + 1, dtype=np.int64)
    np.cumsum(3 * lengths + 5, out=bound_start[1:])
    code = np.empty((int(bound_start[-1]), 4), dtype=np.int32)  # rows past a tree's are unused
    node_pc = np.full(len(names), -1, dtype=np.int64)
    rows = np.zeros(len(trees), dtype=np.int64)
    const_count = np.zeros(len(trees), dtype=np.int64)
    depth = np.zeros(len(trees), dtype=np.int64)
    status = np.zeros(len(trees), dtype=np.int64)
    _lower_batch(table, codes, tree_start, bound_start, int(registers), code, node_pc, rows,
                 const_count, depth, status)  # fmt: skip
    if status.any():
        for t in np.flatnonzero(status):
            lower(trees[int(t)], registers)  # raises the reference lowering's error
        raise AssertionError("the batch lowering refused a tree the reference lowers")
    where = np.flatnonzero(codes == _CODES[sets.CONSTANT]).tolist()
    consts = np.array([nodes[i].value for i in where], dtype=np.float64)
    const_start = np.zeros(len(trees) + 1, dtype=np.int64)
    np.cumsum(const_count, out=const_start[1:])
    out = []
    for t in range(len(trees)):
        b = int(bound_start[t])
        out.append(
            Lowered(
                code=code[b : b + int(rows[t])],
                consts=consts[int(const_start[t]) : int(const_start[t + 1])],
                node_pc=node_pc[int(tree_start[t]) : int(tree_start[t + 1])],
                value_depth=int(depth[t]),
            )
        )
    return out


@njit
def _emit(code, base, st, op, a, b, c):
    row = base + st[0]
    code[row, 0] = op
    code[row, 1] = a
    code[row, 2] = b
    code[row, 3] = c
    st[0] += 1
    return st[0] - 1


@njit
def _push(st):
    st[2] += 1
    if st[2] > st[3]:
        st[3] = st[2]


@njit
def _param(table, codes, g0, n, node_pc, p, parent):
    """The value of the parameter at local index ``p`` (-1 if none); its pc is its parent's."""
    if p >= n or table[codes[g0 + p], 0] != K_PARAM:
        return -1
    node_pc[g0 + p] = node_pc[g0 + parent]
    return table[codes[g0 + p], 2]


@njit
def _lower_part(table, codes, g0, n, base, code, node_pc, st, frames, calls, body, registers):  # noqa: C901
    """Lower the subtree at ``frames[0, 0]``; return the index after it, or -1 if refused.

    ``frames int64 [F, 6]`` rows ``(node, stage, r0, r1, r2, count)``: the node, the
    stage it is at, rows to patch later, and its jump column or children done;
    ``st int64 [5]``: rows emitted, constants, value depth, its maximum, calls made;
    ``calls int64 [C, 3]`` rows ``(row, adf, body)``.
    """
    top = 0
    frames[0, 1] = 0
    j = -1
    while top >= 0:
        i = frames[top, 0]
        if i >= n:
            return -1
        e = codes[g0 + i]
        kind, op, a = table[e, 0], table[e, 1], table[e, 2]
        stage = frames[top, 1]
        if stage == 0:
            node_pc[g0 + i] = st[0]
        nxt, ns, done = -1, 0, -1
        if kind == K_CONST:
            _emit(code, base, st, CONST, st[1], 0, 0)
            st[1] += 1
            _push(st)
            done = i + 1
        elif kind == K_LEAF or kind == K_COND:
            _emit(code, base, st, op, a, 0, 0)
            _push(st)
            done = i + 1
        elif kind == K_ADF:
            row = _emit(code, base, st, CALL, 0, 0, 0)
            k = st[4]
            calls[k, 0], calls[k, 1], calls[k, 2] = row, a, body
            st[4] += 1
            _push(st)
            done = i + 1
        elif kind == K_BIN or kind == K_UNARY:
            if stage == 0:
                nxt, ns = i + 1, 1
            elif stage == 1 and kind == K_BIN:
                nxt, ns = j, 2
            else:
                _emit(code, base, st, op, a, 0, 0)
                if kind == K_BIN:
                    st[2] -= 1
                done = j
        elif kind == K_BRANCH or kind == K_BRANCH_T or kind == K_IF or kind == K_IFGTZ:
            # frames[top, 2]: the jump row; [3]: the skip row; [5]: the jump's column
            if stage == 0:
                nxt, ns = i + 1, 1
                frames[top, 5] = 3
                if kind == K_BRANCH:
                    frames[top, 2] = _emit(code, base, st, JNC, a, 0, 0)
                elif kind == K_BRANCH_T:
                    v = _param(table, codes, g0, n, node_pc, i + 1, i)
                    if v < 0:
                        return -1
                    frames[top, 2] = _emit(code, base, st, JNC, a, v, 0)
                    nxt = i + 2
                elif kind == K_IF and i + 1 < n and table[codes[g0 + i + 1], 0] == K_COND:
                    node_pc[g0 + i + 1] = node_pc[g0 + i]
                    frames[top, 2] = _emit(code, base, st, JNC, table[codes[g0 + i + 1], 2], 0, 0)
                    nxt = i + 2
                elif kind == K_IF and i + 1 < n and table[codes[g0 + i + 1], 0] == K_XYGT:
                    node_pc[g0 + i + 1] = node_pc[g0 + i]
                    v = _param(table, codes, g0, n, node_pc, i + 2, i + 1)
                    if v < 0:
                        return -1
                    cond = table[codes[g0 + i + 1], 2]
                    frames[top, 2] = _emit(code, base, st, JNC, cond, v, 0)
                    nxt = i + 3
                else:  # a test subtree, then a jump on its value
                    ns = 10
            elif stage == 10:
                frames[top, 2] = _emit(code, base, st, JF if kind == K_IF else JNGTZ, 0, 0, 0)
                frames[top, 5] = 1
                st[2] -= 1
                nxt, ns = j, 1
            elif stage == 1:
                frames[top, 3] = _emit(code, base, st, JMP, 0, 0, 0)
                st[2] -= 1
                code[base + frames[top, 2], frames[top, 5]] = st[0]
                nxt, ns = j, 2
            else:
                code[base + frames[top, 3], 1] = st[0]
                done = j
        elif kind == K_DO:
            if stage == 0:
                mode = _param(table, codes, g0, n, node_pc, i + 1, i)
                if mode < 0:
                    return -1
                frames[top, 5] = 0
                nxt, ns = i + 2, 20
                if mode != 0:
                    frames[top, 2] = _emit(code, base, st, RAND, a, 0, 0)
                    ns = 30
            elif stage == 20:  # mode 0: all children, MAX after the second and third
                frames[top, 5] += 1
                if frames[top, 5] >= 2:
                    _emit(code, base, st, MAX, 0, 0, 0)
                    st[2] -= 1
                if frames[top, 5] < a:
                    nxt, ns = j, 20
                else:
                    done = j
            else:  # mode 1: RAND, each child but the last followed by a JMP to the end
                frames[top, 5] += 1
                c = frames[top, 5]
                if c < a:
                    frames[top, 2 + c] = _emit(code, base, st, JMP, 0, 0, 0)  # skips in [3], [4]
                    st[2] -= 1
                    code[base + frames[top, 2], 1 + c] = st[0]
                    nxt, ns = j, 30
                else:
                    for k in range(1, a):
                        code[base + frames[top, 2 + k], 1] = st[0]
                    done = j
        elif kind == K_STORE or kind == K_RECALL:
            if stage == 0:
                reg = _param(table, codes, g0, n, node_pc, i + 1, i)
                if reg < 0 or reg >= registers:
                    return -1
                if kind == K_RECALL:
                    _emit(code, base, st, RECALL, reg, 0, 0)
                    _push(st)
                    done = i + 2
                else:
                    frames[top, 2] = reg
                    nxt, ns = i + 2, 1
            else:
                _emit(code, base, st, STORE, frames[top, 2], 0, 0)
                done = j
        elif kind == K_WALLD or kind == K_XYGT:
            v = _param(table, codes, g0, n, node_pc, i + 1, i)
            if v < 0:
                return -1
            if kind == K_WALLD:
                _emit(code, base, st, WALLD, v, 0, 0)
            else:
                _emit(code, base, st, COND, a, v, 0)
            _push(st)
            done = i + 2
        elif kind == K_TARGET:
            v1 = _param(table, codes, g0, n, node_pc, i + 1, i)
            v2 = _param(table, codes, g0, n, node_pc, i + 2, i)
            if v1 < 0 or v2 < 0:
                return -1
            _emit(code, base, st, op, v1, v2, 0)
            _push(st)
            done = i + 3
        elif kind == K_ANDOR:
            if stage == 0:
                nxt, ns = i + 1, 1
            elif stage == 1:
                frames[top, 2] = _emit(code, base, st, op, 0, 0, 0)
                st[2] -= 1
                nxt, ns = j, 2
            else:
                code[base + frames[top, 2], 1] = st[0]
                done = j
        else:  # a parameter, RETURN below the root, or a name the lowering does not know
            return -1
        if nxt >= 0:
            frames[top, 1] = ns
            top += 1
            frames[top, 0] = nxt
            frames[top, 1] = 0
        else:
            top -= 1
            j = done
    return j


@njit
def _lower_batch(table, codes, tree_start, bound_start, registers, code, node_pc, rows,
                 const_count, depth, status):  # fmt: skip
    """Lower trees ``t`` (nodes ``codes[tree_start[t]:tree_start[t + 1]]``, rows of ``table``).

    ``table int64 [E, 3]`` rows ``(kind, op, a)``; ``codes int64 [N]``; tree ``t``'s code
    goes to ``code int32 [., 4]`` from row ``bound_start[t]`` on, ``rows[t]`` rows,
    addresses relative to its first row; ``node_pc int64 [N]``; ``const_count``,
    ``depth`` (the value depth bound) and ``status`` (0, or 1 for a refused tree)
    are ``int64 [T]``.
    """
    most = 2
    for t in range(len(rows)):
        most = max(most, tree_start[t + 1] - tree_start[t] + 2)
    frames = np.zeros((most, 6), dtype=np.int64)
    calls = np.zeros((most, 3), dtype=np.int64)
    st = np.zeros(5, dtype=np.int64)
    starts = np.zeros(4, dtype=np.int64)
    reach = np.zeros((4, 4), dtype=np.bool_)
    for t in range(len(rows)):
        g0, n, base = tree_start[t], tree_start[t + 1] - tree_start[t], bound_start[t]
        st[:] = 0
        node_pc[g0] = 0
        frames[0, 0] = 1
        j = _lower_part(table, codes, g0, n, base, code, node_pc, st, frames, calls, -1,
                        registers)  # fmt: skip
        if j < 0:
            status[t] = 1
            continue
        _emit(code, base, st, END, 0, 0, 0)
        total = st[3]
        for body in range(4):
            st[2], st[3] = 0, 0
            starts[body] = st[0]
            frames[0, 0] = j
            j = _lower_part(table, codes, g0, n, base, code, node_pc, st, frames, calls, body,
                            registers)  # fmt: skip
            if j < 0:
                break
            _emit(code, base, st, RET, 0, 0, 0)
            total += st[3]
        if j != n:
            status[t] = 1
            continue
        reach[:, :] = False
        for k in range(st[4]):
            if calls[k, 2] >= 0:
                reach[calls[k, 2], calls[k, 1]] = True
        for m in range(4):
            for x in range(4):
                for y in range(4):
                    if reach[x, m] and reach[m, y]:
                        reach[x, y] = True
        cycle = False
        for m in range(4):
            cycle = cycle or reach[m, m]
        if cycle:
            status[t] = 1
            continue
        for k in range(st[4]):
            code[base + calls[k, 0], 1] = starts[calls[k, 1]]
        rows[t] = st[0]
        const_count[t] = st[1]
        depth[t] = total + 1
