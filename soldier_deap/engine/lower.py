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
population at once (names to integers by the tables below, then a numba loop),
and :func:`soldier_deap.engine.pack.pack` joins lowered programs into the arrays
one kernel call plays.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from deap import gp

from soldier_deap import codes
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

LEAVES = {
    "MY_X_POS": (XPOS,), "MY_Y_POS": (YPOS,), "MY_DIRECTION": (DIR,),
    "TURN_LEFT": (TURN, -1), "TURN_RIGHT": (TURN, 1), "TURN_AROUND": (TURN, 4),
    "TURN_TO_IHB": (TURN_TO, IHB), "TURN_TO_IWG": (TURN_TO, IWG),
    "PUSH_MY_POSITION": (PUSH_MY,), "PUSH_SAFE_POSITION": (PUSH_SAFE,),
    "DISTANCE_TO_IHB": (DIST_TOP, IHB), "DISTANCE_TO_IWG": (DIST_TOP, IWG),
    "POP_IHB": (POP, IHB), "POP_IWG": (POP, IWG),
    "MY_POSITION": (CELL_MY,), "ENEMY_POSITION": (CELL_ENEMY,), "SAFE_POSITION": (CELL_SAFE,),
    "TOP_IHB": (CELL_TOP, IHB), "TOP_IWG": (CELL_TOP, IWG),
}  # fmt: skip
ACTIONS = {
    "MOVE_FORWARD": codes.MOVE_FORWARD, "MOVE_BACKWARD": codes.MOVE_BACKWARD,
    "MOVE_LEFT": codes.MOVE_LEFT, "MOVE_RIGHT": codes.MOVE_RIGHT, "UNDO_MOVE": codes.UNDO_MOVE,
    "SHOOT": codes.SHOOT, "MOVE_TO_IHB": codes.MOVE_TO_IHB, "MOVE_TO_IWG": codes.MOVE_TO_IWG,
    "NOTHING": codes.NOTHING,
}  # fmt: skip
CONDITIONS = {  # typed-set boolean leaves
    "I_AM_HURT": C_HURT, "I_CAN_SEE_IT": C_SEES, "I_HAVE_SEEN_IT": C_SEEN,
    "I_HAVE_HURT_IT": C_HURT_IT, "WE_SEE_EACH_OTHER": C_WE_SEE,
    "IWG_CLOSE": C_IWG_CLOSE, "IHB_CLOSE": C_IHB_CLOSE,
}  # fmt: skip
BRANCHES = {  # plain and stack sets: two children, a built-in condition
    "IF_I_AM_HURT": C_HURT, "IF_I_CAN_SEE_IT": C_SEES, "IF_I_HAVE_SEEN_IT": C_SEEN,
    "IF_I_HAVE_HURT_IT": C_HURT_IT, "IF_WE_SEE_EACH_OTHER": C_WE_SEE,
    "IF_IWG_CLOSE": C_IWG_CLOSE, "IF_IHB_CLOSE": C_IHB_CLOSE,
}  # fmt: skip
THRESHOLDS = {"IFXGT": C_X_GT, "IFYGT": C_Y_GT, "X_GT": C_X_GT, "Y_GT": C_Y_GT}
CELL_OPS = {  # typed-set nodes of one cell child: (op, a)
    "CLOSE": (CLOSE_CELL, 0), "PUSH_IHB": (PUSH_CELL, IHB), "PUSH_IWG": (PUSH_CELL, IWG),
    "DISTANCE_TO": (DIST_CELL, 0), "TURN_TO": (TURN_TO_CELL, 0), "MOVE_TO": (ACT_CELL, 0),
}  # fmt: skip
UNARY = {"NOT": NOT, "GTZ": GTZ}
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
        if name in LEAVES:
            self.emit(*LEAVES[name])
            self.push()
            return i + 1
        if name in ACTIONS:
            self.emit(ACT, ACTIONS[name])
            self.push()  # never runs on, but keeps the parent's depth count uniform
            return i + 1
        if name in CONDITIONS:
            self.emit(COND, CONDITIONS[name])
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
        if name in BRANCHES or name in ("IFXGT", "IFYGT"):
            threshold, j = (0, i + 1) if name in BRANCHES else self.param(i + 1, i)
            cond = BRANCHES[name] if name in BRANCHES else THRESHOLDS[name]
            return self.branches(j, self.emit(JNC, cond, threshold), 3)
        if name in ("IF", "IF_NUMBER"):
            test = self.tree[i + 1]
            if test.name in CONDITIONS or test.name in ("X_GT", "Y_GT"):
                # A leaf test becomes the jump itself; it is evaluated exactly when IF is.
                self.node_pc[i + 1] = self.node_pc[i]
                if test.name in CONDITIONS:
                    row, j = self.emit(JNC, CONDITIONS[test.name]), i + 2
                else:
                    threshold, j = self.param(i + 2, i + 1)
                    row = self.emit(JNC, THRESHOLDS[test.name], threshold)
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
            self.emit(COND, THRESHOLDS[name], threshold)
            self.push()
            return j
        if name in CELL_OPS or name in UNARY:
            j = self.node(i + 1)
            self.emit(*(CELL_OPS[name] if name in CELL_OPS else (UNARY[name],)))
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


def disassemble(lowered):
    """Return the code of a :class:`Lowered` as readable lines (``list[str]``), for tests."""
    lines = []
    for pc, (op, a, b, c) in enumerate(lowered.code.tolist()):
        lines.append(f"{pc:4d} {OPCODE_NAMES[op]} {a} {b} {c}")
    return lines
