"""DEAP program trees -> flat bytecode for the numba interpreter (:mod:`.kernels`).

A program of any of the three primitive sets becomes a linear code for a small
stack machine: ``int32 [m, 4]`` rows ``(op, a, b, c)`` and a pool of float
constants. Every node leaves exactly one float on the value stack (typed-set
booleans are 0.0 / 1.0, cells are the cell index or -1.0 for no cell), unless
an action ends the run. Layout, for a tree ``RETURN(main, b1, b2, b3, b4)``::

    [main][END] [b1][RET] [b2][RET] [b3][RET] [b4][RET]

ADF calls are ``CALL`` to a body, which ends in ``RET``. Conditions are
conditional jumps; ``DO`` mode 0 runs its children and keeps the larger value
with ``MAX``; mode 1 is ``RAND k, L1, L2``: it draws ``below(k)`` from the
battle's stream and falls through to child 0 or jumps to child 1 or 2.

The code of every subtree is contiguous and is only ever entered at its first
row, so the number of times a node was evaluated is the execution count of the
first row of its code: :attr:`Lowered.node_pc` maps each tree node to that row
(parameter nodes to their parent's; RETURN to the main tree's, once per run).

:func:`pack` joins many lowered programs (and multi-gene individuals with their
encoded selectors, :mod:`soldier_deap.contexts`) into concatenated arrays with
offsets and absolute addresses, so one kernel call plays them all.

:func:`lower` is the readable statement; :func:`lower_many` gives the same code
for a whole population at once (names to integers by table, then a numba loop).
:func:`distinct` groups the individuals of a pack whose reachable code is the
same, so that the engine plays each behaviour once.
"""

from __future__ import annotations

from dataclasses import dataclass
from itertools import chain
from operator import attrgetter

import numpy as np
from deap import gp

from soldier_deap import codes, contexts
from soldier_deap.engine import jit
from soldier_deap.engine.arrays import ProgramArrays, SelectorArrays
from soldier_deap.engine.jit import njit
from soldier_deap.programs import sets

# -- opcodes (rows of ``code``: op, a, b, c) ---------------------------------------
OPCODE_NAMES = (
    "CONST", "ADD", "SUB", "MAX", "JMP", "JNC", "JNGTZ", "JF", "ANDJ", "ORJ", "RAND",
    "CALL", "RET", "END", "ACT", "ACT_CELL", "XPOS", "YPOS", "DIR", "WALLD", "TURN",
    "TURN_TO", "TURN_TO_CELL", "RECALL", "STORE", "PUSH_MY", "PUSH_TARGET", "PUSH_SAFE",
    "PUSH_CELL", "DIST_TOP", "DIST_CELL", "POP", "CELL_MY", "CELL_ENEMY", "CELL_SAFE",
    "CELL_TOP", "CELL_TARGET", "COND", "CLOSE_CELL", "NOT", "GTZ",
)  # fmt: skip
(
    CONST, ADD, SUB, MAX, JMP, JNC, JNGTZ, JF, ANDJ, ORJ, RAND,
    CALL, RET, END, ACT, ACT_CELL, XPOS, YPOS, DIR, WALLD, TURN,
    TURN_TO, TURN_TO_CELL, RECALL, STORE, PUSH_MY, PUSH_TARGET, PUSH_SAFE,
    PUSH_CELL, DIST_TOP, DIST_CELL, POP, CELL_MY, CELL_ENEMY, CELL_SAFE,
    CELL_TOP, CELL_TARGET, COND, CLOSE_CELL, NOT, GTZ,
) = range(len(OPCODE_NAMES))  # fmt: skip

# Conditions of JNC (jump when false) and COND (push 0.0 / 1.0); ``b`` is the threshold.
C_HURT, C_SEES, C_SEEN, C_HURT_IT, C_WE_SEE, C_IWG_CLOSE, C_IHB_CLOSE, C_X_GT, C_Y_GT = range(9)
IHB, IWG = 0, 1
"""Stack operands of the TURN_TO, PUSH_CELL, DIST_TOP, POP and CELL_TOP rows."""

# Which operand columns hold code addresses, and which a constant index, per opcode.
ADDRESS_COLUMNS = np.zeros((len(OPCODE_NAMES), 4), dtype=bool)
for _op, _cols in {JMP: (1,), JNC: (3,), JNGTZ: (1,), JF: (1,), ANDJ: (1,), ORJ: (1,),
                   RAND: (2, 3), CALL: (1,)}.items():  # fmt: skip
    ADDRESS_COLUMNS[_op, list(_cols)] = True
CONST_COLUMNS = np.zeros((len(OPCODE_NAMES), 4), dtype=bool)
CONST_COLUMNS[CONST, 1] = True

CALL_DEPTH = 8
"""Size of the interpreter's return stack (ADF calls nest at most 4 deep)."""

_LEAVES = {
    "MY_X_POS": (XPOS,), "MY_Y_POS": (YPOS,), "MY_DIRECTION": (DIR,),
    "TURN_LEFT": (TURN, -1), "TURN_RIGHT": (TURN, 1), "TURN_AROUND": (TURN, 4),
    "TURN_TO_IHB": (TURN_TO, IHB), "TURN_TO_IWG": (TURN_TO, IWG),
    "PUSH_MY_POSITION": (PUSH_MY,), "PUSH_SAFE_POSITION": (PUSH_SAFE,),
    "DISTANCE_TO_IHB": (DIST_TOP, IHB), "DISTANCE_TO_IWG": (DIST_TOP, IWG),
    "POP_IHB": (POP, IHB), "POP_IWG": (POP, IWG),
    "MY_POSITION": (CELL_MY,), "ENEMY_POSITION": (CELL_ENEMY,), "SAFE_POSITION": (CELL_SAFE,),
    "TOP_IHB": (CELL_TOP, IHB), "TOP_IWG": (CELL_TOP, IWG),
}  # fmt: skip
_ACTIONS = {
    "MOVE_FORWARD": codes.MOVE_FORWARD, "MOVE_BACKWARD": codes.MOVE_BACKWARD,
    "MOVE_LEFT": codes.MOVE_LEFT, "MOVE_RIGHT": codes.MOVE_RIGHT, "UNDO_MOVE": codes.UNDO_MOVE,
    "SHOOT": codes.SHOOT, "MOVE_TO_IHB": codes.MOVE_TO_IHB, "MOVE_TO_IWG": codes.MOVE_TO_IWG,
    "NOTHING": codes.NOTHING,
}  # fmt: skip
_CONDITIONS = {  # typed-set boolean leaves
    "I_AM_HURT": C_HURT, "I_CAN_SEE_IT": C_SEES, "I_HAVE_SEEN_IT": C_SEEN,
    "I_HAVE_HURT_IT": C_HURT_IT, "WE_SEE_EACH_OTHER": C_WE_SEE,
    "IWG_CLOSE": C_IWG_CLOSE, "IHB_CLOSE": C_IHB_CLOSE,
}  # fmt: skip
_BRANCHES = {  # plain and stack sets: two children, a built-in condition
    "IF_I_AM_HURT": C_HURT, "IF_I_CAN_SEE_IT": C_SEES, "IF_I_HAVE_SEEN_IT": C_SEEN,
    "IF_I_HAVE_HURT_IT": C_HURT_IT, "IF_WE_SEE_EACH_OTHER": C_WE_SEE,
    "IF_IWG_CLOSE": C_IWG_CLOSE, "IF_IHB_CLOSE": C_IHB_CLOSE,
}  # fmt: skip
_THRESHOLDS = {"IFXGT": C_X_GT, "IFYGT": C_Y_GT, "X_GT": C_X_GT, "Y_GT": C_Y_GT}
_CELL_OPS = {  # typed-set nodes of one cell child: (op, a)
    "CLOSE": (CLOSE_CELL, 0), "PUSH_IHB": (PUSH_CELL, IHB), "PUSH_IWG": (PUSH_CELL, IWG),
    "DISTANCE_TO": (DIST_CELL, 0), "TURN_TO": (TURN_TO_CELL, 0), "MOVE_TO": (ACT_CELL, 0),
}  # fmt: skip
_UNARY = {"NOT": NOT, "GTZ": GTZ}
ADF_INDEX = {name: k for k, name in enumerate(sets.ADF_NAMES)}


@dataclass(frozen=True)
class Lowered:
    """One program as bytecode (addresses relative to its first row).

    Attributes:
        code: ``int32 [m, 4]`` rows ``(op, a, b, c)``; row 0 starts the main tree.
        consts: ``float64 [k]``, the float constants ``CONST`` rows index.
        node_pc: ``int64 [len(tree)]``, the row whose execution count is the
            node's evaluation count.
        value_depth: An upper bound of the value stack's depth in a run.
    """

    code: np.ndarray
    consts: np.ndarray
    node_pc: np.ndarray
    value_depth: int


def _is_parameter(node):
    return node.arity == 0 and isinstance(node.value, int) and node.ret in sets.PARAMETER_TYPES


def _is_constant(node):
    return isinstance(node, gp.Terminal) and node.name == sets.CONSTANT


class _Lowerer:
    def __init__(self, tree, registers):
        self.tree = tree
        self.registers = registers
        self.code = []
        self.consts = []
        self.node_pc = np.full(len(tree), -1, dtype=np.int64)
        self.depth = 0
        self.max_depth = 0
        self.calls = []  # (row, adf index, body the call is in: -1 main, else 0..3)
        self.body = -1

    def emit(self, op, a=0, b=0, c=0):
        self.code.append([op, a, b, c])
        return len(self.code) - 1

    def push(self):
        self.depth += 1
        self.max_depth = max(self.max_depth, self.depth)

    def param(self, i, parent):
        node = self.tree[i]
        if not _is_parameter(node):
            raise ValueError(f"node {i} ({node.name}) should be an integer parameter")
        self.node_pc[i] = self.node_pc[parent]
        return int(node.value), i + 1

    def branches(self, i, jump_row, column):
        """Emit the two branches at ``i``; ``jump_row``'s ``column`` goes to the second."""
        i = self.node(i)
        skip = self.emit(JMP)
        self.depth -= 1  # the second branch starts at the depth the first did
        self.code[jump_row][column] = len(self.code)
        i = self.node(i)
        self.code[skip][1] = len(self.code)
        return i

    def node(self, i):  # noqa: C901 - one case per node kind, as closures.py has
        """Emit the subtree at ``i``; return the index after it."""
        node = self.tree[i]
        name = node.name
        self.node_pc[i] = len(self.code)
        if _is_constant(node):
            self.consts.append(float(node.value))
            self.emit(CONST, len(self.consts) - 1)
            self.push()
            return i + 1
        if name in _LEAVES:
            self.emit(*_LEAVES[name])
            self.push()
            return i + 1
        if name in _ACTIONS:
            self.emit(ACT, _ACTIONS[name])
            self.push()  # never runs on, but keeps the parent's depth count uniform
            return i + 1
        if name in _CONDITIONS:
            self.emit(COND, _CONDITIONS[name])
            self.push()
            return i + 1
        if name in ADF_INDEX:
            self.calls.append((self.emit(CALL), ADF_INDEX[name], self.body))
            self.push()
            return i + 1
        if name in ("ADD", "SUBTRACT"):
            i = self.node(self.node(i + 1))
            self.emit(ADD if name == "ADD" else SUB)
            self.depth -= 1
            return i
        if name in _BRANCHES or name in ("IFXGT", "IFYGT"):
            threshold, j = (0, i + 1) if name in _BRANCHES else self.param(i + 1, i)
            cond = _BRANCHES[name] if name in _BRANCHES else _THRESHOLDS[name]
            return self.branches(j, self.emit(JNC, cond, threshold), 3)
        if name in ("IF", "IF_NUMBER"):
            test = self.tree[i + 1]
            if test.name in _CONDITIONS or test.name in ("X_GT", "Y_GT"):
                # A leaf test becomes the jump itself; it is evaluated exactly when IF is.
                self.node_pc[i + 1] = self.node_pc[i]
                if test.name in _CONDITIONS:
                    row, j = self.emit(JNC, _CONDITIONS[test.name]), i + 2
                else:
                    threshold, j = self.param(i + 2, i + 1)
                    row = self.emit(JNC, _THRESHOLDS[test.name], threshold)
                return self.branches(j, row, 3)
            j = self.node(i + 1)
            row = self.emit(JF)
            self.depth -= 1
            return self.branches(j, row, 1)
        if name == "IFGTZ":
            j = self.node(i + 1)
            row = self.emit(JNGTZ)
            self.depth -= 1
            return self.branches(j, row, 1)
        if name in ("DO_TWO", "DO_THREE"):
            return self.do(i, 2 if name == "DO_TWO" else 3)
        if name == "STORE_IN_REGISTER":
            register, j = self.param(i + 1, i)
            self.check_register(register)
            j = self.node(j)
            self.emit(STORE, register)
            return j
        if name == "RECALL_REGISTER":
            register, j = self.param(i + 1, i)
            self.check_register(register)
            self.emit(RECALL, register)
            self.push()
            return j
        if name == "DISTANCE_IN_DIRECTION":
            relative, j = self.param(i + 1, i)
            self.emit(WALLD, relative)
            self.push()
            return j
        if name in ("PUSH_TARGET_POSITION", "TARGET_POSITION"):
            relative, j = self.param(i + 1, i)
            distance, j = self.param(j, i)
            self.emit(
                PUSH_TARGET if name == "PUSH_TARGET_POSITION" else CELL_TARGET, relative, distance
            )
            self.push()
            return j
        if name in ("X_GT", "Y_GT"):
            threshold, j = self.param(i + 1, i)
            self.emit(COND, _THRESHOLDS[name], threshold)
            self.push()
            return j
        if name in _CELL_OPS or name in _UNARY:
            j = self.node(i + 1)
            self.emit(*(_CELL_OPS[name] if name in _CELL_OPS else (_UNARY[name],)))
            return j
        if name in ("AND", "OR"):
            j = self.node(i + 1)
            row = self.emit(ANDJ if name == "AND" else ORJ)
            self.depth -= 1  # popped when it goes on to the second child
            j = self.node(j)
            self.code[row][1] = len(self.code)
            return j
        raise ValueError(f"node {i} ({name}) has no lowering (not a soldier node)")

    def do(self, i, k):
        mode, j = self.param(i + 1, i)
        if mode == 0:
            j = self.node(j)
            for _ in range(k - 1):
                j = self.node(j)
                self.emit(MAX)
                self.depth -= 1
            return j
        row = self.emit(RAND, k)
        skips = []
        for child in range(k):
            if child:
                self.depth -= 1
                self.code[row][1 + child] = len(self.code)
            j = self.node(j)
            if child < k - 1:
                skips.append(self.emit(JMP))
        for skip in skips:
            self.code[skip][1] = len(self.code)
        return j

    def check_register(self, register):
        if not 0 <= register < self.registers:
            raise ValueError(f"register {register} out of range 0..{self.registers - 1}")

    def program(self):
        tree = self.tree
        if not tree or tree[0].name != "RETURN" or tree[0].arity != 5:
            raise ValueError("a program's root must be RETURN with five children")
        self.node_pc[0] = 0
        i = self.node(1)
        self.emit(END)
        depths, starts = [self.max_depth], []
        for body in range(4):
            self.body, self.depth, self.max_depth = body, 0, 0
            starts.append(len(self.code))
            i = self.node(i)
            self.emit(RET)
            depths.append(self.max_depth)
        if i != len(tree):
            raise ValueError(f"tree has {len(tree) - i} nodes after RETURN's five children")
        _check_acyclic(self.calls)
        for row, adf, _ in self.calls:
            self.code[row][1] = starts[adf]
        return Lowered(
            code=np.asarray(self.code, dtype=np.int32).reshape(-1, 4),
            consts=np.asarray(self.consts, dtype=np.float64),
            node_pc=self.node_pc,
            value_depth=sum(depths) + 1,
        )


def _check_acyclic(calls):
    """Refuse ADF bodies that call each other in a cycle (the reference would recurse forever)."""
    edges = {b: {adf for _, adf, body in calls if body == b} for b in range(4)}
    state = [0] * 4  # 0 unseen, 1 on the path, 2 done

    def visit(b):
        state[b] = 1
        for nxt in edges[b]:
            if state[nxt] == 1:
                raise ValueError(
                    f"ADF{b + 1}'s body calls ADF{nxt + 1} in a cycle; repair the tree"
                )
            if state[nxt] == 0:
                visit(nxt)
        state[b] = 2

    for b in range(4):
        if state[b] == 0:
            visit(b)


def lower(tree, registers=8):
    """Lower one program tree (``gp.PrimitiveTree`` of any soldier set) to :class:`Lowered`.

    ``registers`` is ``rules.registers``; a register parameter beyond it is refused.
    Raises ``ValueError`` for a tree that is no soldier program.
    """
    return _Lowerer(tree, registers).program()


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
        genes: The :class:`Lowered` genes, flat, in order.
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

    ``individuals`` is a list of lists of :class:`Lowered` (the genes of each);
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


def disassemble(lowered):
    """Return the code of a :class:`Lowered` as readable lines (``list[str]``), for tests."""
    lines = []
    for pc, (op, a, b, c) in enumerate(lowered.code.tolist()):
        lines.append(f"{pc:4d} {OPCODE_NAMES[op]} {a} {b} {c}")
    return lines


# -- batch lowering: one pass over DEAP's prefix lists, per-name tables, numba -------------
#
# :func:`lower_many` gives exactly what :func:`lower` gives, tree by tree, at a small
# fraction of the cost: Python only reads each node's name (and a constant's value), a
# per-name table turns names into small integers, and :func:`_lower_batch` (numba)
# restates :class:`_Lowerer` as a loop over an explicit stack of frames. A tree it
# refuses is lowered again by :func:`lower`, which raises the error it would raise.

(
    K_UNKNOWN, K_CONST, K_PARAM, K_LEAF, K_COND, K_ADF, K_BIN, K_BRANCH, K_BRANCH_T,
    K_IF, K_IFGTZ, K_DO, K_STORE, K_RECALL, K_WALLD, K_TARGET, K_XYGT, K_UNARY, K_ANDOR,
    K_RETURN,
) = range(20)  # fmt: skip


def _name_table():
    """``{name: (kind, op, a)}`` of every node name the lowering knows."""
    table = {sets.CONSTANT: (K_CONST, CONST, 0), "RETURN": (K_RETURN, 0, 0)}
    for name, row in _LEAVES.items():
        table[name] = (K_LEAF, row[0], row[1] if len(row) > 1 else 0)
    for name, action in _ACTIONS.items():
        table[name] = (K_LEAF, ACT, action)
    for name, cond in _CONDITIONS.items():
        table[name] = (K_COND, COND, cond)
    for name, k in ADF_INDEX.items():
        table[name] = (K_ADF, CALL, k)
    table["ADD"], table["SUBTRACT"] = (K_BIN, ADD, 0), (K_BIN, SUB, 0)
    for name, cond in _BRANCHES.items():
        table[name] = (K_BRANCH, JNC, cond)
    table["IFXGT"], table["IFYGT"] = (K_BRANCH_T, JNC, C_X_GT), (K_BRANCH_T, JNC, C_Y_GT)
    table["IF"] = table["IF_NUMBER"] = (K_IF, 0, 0)
    table["IFGTZ"] = (K_IFGTZ, JNGTZ, 0)
    table["DO_TWO"], table["DO_THREE"] = (K_DO, 0, 2), (K_DO, 0, 3)
    table["STORE_IN_REGISTER"] = (K_STORE, STORE, 0)
    table["RECALL_REGISTER"] = (K_RECALL, RECALL, 0)
    table["DISTANCE_IN_DIRECTION"] = (K_WALLD, WALLD, 0)
    table["PUSH_TARGET_POSITION"] = (K_TARGET, PUSH_TARGET, 0)
    table["TARGET_POSITION"] = (K_TARGET, CELL_TARGET, 0)
    table["X_GT"], table["Y_GT"] = (K_XYGT, COND, C_X_GT), (K_XYGT, COND, C_Y_GT)
    for name, (op, a) in _CELL_OPS.items():
        table[name] = (K_UNARY, op, a)
    for name, op in _UNARY.items():
        table[name] = (K_UNARY, op, 0)
    table["AND"], table["OR"] = (K_ANDOR, ANDJ, 0), (K_ANDOR, ORJ, 0)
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
