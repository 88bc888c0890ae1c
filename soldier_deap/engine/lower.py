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

:func:`lower` is the readable statement of the lowering, one tree at a time;
:func:`soldier_deap.engine.batch.lower_many` gives the same code for a whole
population at once (names to integers by the node table, then a numba loop),
and :func:`soldier_deap.engine.pack.pack` joins lowered programs into the arrays
one kernel call plays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from deap import gp

from soldier_deap.programs import nodes, sets

# -- opcodes (rows of ``code``: op, a, b, c) ---------------------------------------
OPCODE_NAMES = (
    "CONST", "ADD", "SUB", "MAX", "JMP", "JNC", "JNGTZ", "JF", "ANDJ", "ORJ", "RAND",
    "CALL", "RET", "END", "ACT", "ACT_CELL", "XPOS", "YPOS", "DIR", "WALLD", "TURN",
    "TURN_TO", "TURN_TO_CELL", "RECALL", "STORE", "PUSH_MY", "PUSH_TARGET", "PUSH_SAFE",
    "PUSH_CELL", "DIST_TOP", "DIST_CELL", "POP", "CELL_MY", "CELL_ENEMY", "CELL_SAFE",
    "CELL_TOP", "CELL_TARGET", "COND", "CLOSE_CELL", "NOT", "GTZ", "DIST_ENEMY",
)  # fmt: skip
(
    CONST, ADD, SUB, MAX, JMP, JNC, JNGTZ, JF, ANDJ, ORJ, RAND,
    CALL, RET, END, ACT, ACT_CELL, XPOS, YPOS, DIR, WALLD, TURN,
    TURN_TO, TURN_TO_CELL, RECALL, STORE, PUSH_MY, PUSH_TARGET, PUSH_SAFE,
    PUSH_CELL, DIST_TOP, DIST_CELL, POP, CELL_MY, CELL_ENEMY, CELL_SAFE,
    CELL_TOP, CELL_TARGET, COND, CLOSE_CELL, NOT, GTZ, DIST_ENEMY,
) = range(len(OPCODE_NAMES))  # fmt: skip

OPCODES = {name: op for op, name in enumerate(OPCODE_NAMES)}
"""Opcode name -> number. What each node lowers to is its row of the node table
(:mod:`soldier_deap.programs.nodes`), which names its opcode."""

# Which operand columns hold code addresses, and which a constant index, per opcode.
ADDRESS_COLUMNS = np.zeros((len(OPCODE_NAMES), 4), dtype=bool)
for _op, _cols in {JMP: (1,), JNC: (3,), JNGTZ: (1,), JF: (1,), ANDJ: (1,), ORJ: (1,),
                   RAND: (2, 3), CALL: (1,)}.items():  # fmt: skip
    ADDRESS_COLUMNS[_op, list(_cols)] = True
CONST_COLUMNS = np.zeros((len(OPCODE_NAMES), 4), dtype=bool)
CONST_COLUMNS[CONST, 1] = True

CALL_DEPTH = 8
"""Size of the interpreter's return stack (ADF calls nest at most 4 deep)."""

LOWERING = {
    row.name: (row.shape, OPCODES[row.op] if row.op else 0, row.operand)
    for row in nodes.NODES.values()
}
"""Node name -> ``(shape, opcode number, operand)``: the node table with its opcodes numbered,
as both lowerings read it."""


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

    def node(self, i):  # noqa: C901 - one case per shape of the node table
        """Emit the subtree at ``i``; return the index after it."""
        node = self.tree[i]
        self.node_pc[i] = len(self.code)
        if _is_constant(node):
            self.consts.append(float(node.value))
            self.emit(CONST, len(self.consts) - 1)
            self.push()
            return i + 1
        shape, op, operand = LOWERING.get(node.name, (None, 0, 0))
        if shape in ("leaf", "cond"):  # a sensor, turn, stack node, action or typed condition
            self.emit(op, operand)
            self.push()  # an action never runs on, but keeps the parent's depth count uniform
            return i + 1
        if shape == "adf":
            self.calls.append((self.emit(CALL), operand, self.body))
            self.push()
            return i + 1
        if shape == "bin":
            i = self.node(self.node(i + 1))
            self.emit(op)
            self.depth -= 1
            return i
        if shape in ("branch", "branch_t"):
            threshold, j = (0, i + 1) if shape == "branch" else self.param(i + 1, i)
            return self.branches(j, self.emit(JNC, operand, threshold), 3)
        if shape == "if":
            test_shape, _, test_cond = LOWERING.get(self.tree[i + 1].name, (None, 0, 0))
            if test_shape in ("cond", "xygt"):
                # A leaf test becomes the jump itself; it is evaluated exactly when IF is.
                self.node_pc[i + 1] = self.node_pc[i]
                if test_shape == "cond":
                    jump, j = self.emit(JNC, test_cond), i + 2
                else:
                    threshold, j = self.param(i + 2, i + 1)
                    jump = self.emit(JNC, test_cond, threshold)
                return self.branches(j, jump, 3)
            j = self.node(i + 1)
            jump = self.emit(JF)
            self.depth -= 1
            return self.branches(j, jump, 1)
        if shape == "ifgtz":
            j = self.node(i + 1)
            jump = self.emit(op)
            self.depth -= 1
            return self.branches(j, jump, 1)
        if shape == "do":
            return self.do(i, operand)
        if shape == "store":
            register, j = self.param(i + 1, i)
            self.check_register(register)
            j = self.node(j)
            self.emit(op, register)
            return j
        if shape in ("recall", "walld"):  # one parameter: a register, a direction
            value, j = self.param(i + 1, i)
            if shape == "recall":
                self.check_register(value)
            self.emit(op, value)
            self.push()
            return j
        if shape == "xygt":  # a typed threshold condition
            threshold, j = self.param(i + 1, i)
            self.emit(op, operand, threshold)
            self.push()
            return j
        if shape == "target":
            relative, j = self.param(i + 1, i)
            distance, j = self.param(j, i)
            self.emit(op, relative, distance)
            self.push()
            return j
        if shape == "unary":
            j = self.node(i + 1)
            self.emit(op, operand)
            return j
        if shape == "andor":
            j = self.node(i + 1)
            jump = self.emit(op)
            self.depth -= 1  # popped when it goes on to the second child
            j = self.node(j)
            self.code[jump][1] = len(self.code)
            return j
        raise ValueError(f"node {i} ({node.name}) has no lowering (not a soldier node)")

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


def disassemble(lowered):
    """Return the code of a :class:`Lowered` as readable lines (``list[str]``), for tests."""
    lines = []
    for pc, (op, a, b, c) in enumerate(lowered.code.tolist()):
        lines.append(f"{pc:4d} {OPCODE_NAMES[op]} {a} {b} {c}")
    return lines
