"""The node table: what every soldier node does, and how the fast engine lowers it.

One row per node name of any set (RULES section 7). A row holds the node's
semantics for the reference engine (its closure builder in
:mod:`.closures`) and its lowering for the fast engine: the *shape* of code
it becomes and the opcode and operand of the row it emits. The readable
lowering (:mod:`soldier_deap.engine.lower`) and the batch lowering
(:mod:`soldier_deap.engine.batch`) build their tables from this one, and the
primitive sets (:mod:`.sets`) take each node's closure from it.

The *types* and *order* of a node are a set's own (``sets.PLAIN_NODES``,
``STACK_NODES``, ``TYPED_NODES``): ``IFGTZ`` returns a number in the plain set
and an action in the typed one, and the order in which a set registers its
nodes is the order of DEAP's draws, which fixes what a seed makes (the
shipped champions' commands depend on it), and it differs from set to set.

So adding a node means: its closure in :mod:`.closures`, its row here, its
signature in the sets that have it, and, only if no opcode does what it
does, an opcode and its case in the interpreter (:mod:`soldier_deap.engine.kernels`).

Opcodes are named by their names in ``engine.lower.OPCODE_NAMES`` (the engine
numbers them); operands are integers, the code tables of :mod:`soldier_deap.codes`
where they name a condition, a stack or an action.
"""

from dataclasses import dataclass

from soldier_deap import codes
from soldier_deap.programs import closures as c

SHAPES = (
    "leaf",  # one row (op, operand), one value pushed: sensors, turns, stacks, actions
    "cond",  # typed condition leaf: a COND row pushing 0.0 / 1.0
    "adf",  # a CALL to ADF body ``operand``
    "bin",  # two children, then the op (ADD, SUB)
    "branch",  # two children chosen by condition ``operand`` (a JNC row)
    "branch_t",  # a threshold parameter, then two children chosen by condition ``operand``
    "if",  # typed IF / IF_NUMBER: a test child, then two children
    "ifgtz",  # a number child, then two children chosen by its sign
    "do",  # a mode parameter, then ``operand`` children
    "store",  # a register parameter, then a child stored into it
    "recall",  # a register parameter
    "walld",  # a direction parameter
    "target",  # a direction and a distance parameter
    "xygt",  # typed threshold condition: a threshold parameter
    "unary",  # one child, then the op (cell ops, NOT, GTZ)
    "andor",  # typed AND / OR: two children, the second skipped when the first decides
    "return",  # the root
)
"""How a node lowers: the shapes of code :class:`soldier_deap.engine.lower._Lowerer` emits."""


@dataclass(frozen=True)
class Node:
    """One row of the node table.

    Attributes:
        name: The node's name as the paper and behaviour files spell it.
        build: Its closure builder (:mod:`.closures`), registered with DEAP.
        shape: How it lowers, one of :data:`SHAPES`.
        op: The name of the opcode its row uses (``""`` for shapes that emit
            only jumps, such as ``if`` and ``do``).
        operand: The row's first operand (or, for ``do``, its children): an int.
    """

    name: str
    build: object
    shape: str
    op: str = ""
    operand: int = 0


def _rows():
    leaf = {
        "MY_X_POS": ("XPOS", 0),
        "MY_Y_POS": ("YPOS", 0),
        "MY_DIRECTION": ("DIR", 0),
        "TURN_LEFT": ("TURN", -1),
        "TURN_RIGHT": ("TURN", 1),
        "TURN_AROUND": ("TURN", 4),
        "TURN_TO_IHB": ("TURN_TO", codes.IHB),
        "TURN_TO_IWG": ("TURN_TO", codes.IWG),
        "PUSH_MY_POSITION": ("PUSH_MY", 0),
        "PUSH_SAFE_POSITION": ("PUSH_SAFE", 0),
        "DISTANCE_TO_IHB": ("DIST_TOP", codes.IHB),
        "DISTANCE_TO_IWG": ("DIST_TOP", codes.IWG),
        "DISTANCE_TO_ENEMY": ("DIST_ENEMY", 0),
        "POP_IHB": ("POP", codes.IHB),
        "POP_IWG": ("POP", codes.IWG),
        "MY_POSITION": ("CELL_MY", 0),
        "ENEMY_POSITION": ("CELL_ENEMY", 0),
        "SAFE_POSITION": ("CELL_SAFE", 0),
        "TOP_IHB": ("CELL_TOP", codes.IHB),
        "TOP_IWG": ("CELL_TOP", codes.IWG),
        # actions: the first one reached ends the run (MOVE_TO_CELL is the typed MOVE_TO,
        # whose cell is a child: a "unary" row below)
        **{a.name: ("ACT", int(a)) for a in codes.Action if a is not codes.Action.MOVE_TO_CELL},
    }
    conditions = {
        "I_AM_HURT": codes.C_HURT,
        "I_CAN_SEE_IT": codes.C_SEES,
        "I_HAVE_SEEN_IT": codes.C_SEEN,
        "I_HAVE_HURT_IT": codes.C_HURT_IT,
        "WE_SEE_EACH_OTHER": codes.C_WE_SEE,
        "IWG_CLOSE": codes.C_IWG_CLOSE,
        "IHB_CLOSE": codes.C_IHB_CLOSE,
        "I_CAN_SNEAK_UP": codes.C_CAN_SNEAK,  # typed-stealth; IF_ form: stack-stealth
    }
    rows = [Node("RETURN", c.RETURN, "return")]
    rows += [Node(name, getattr(c, name), "leaf", op, a) for name, (op, a) in leaf.items()]
    rows += [Node(name, getattr(c, name), "cond", "COND", k) for name, k in conditions.items()]
    # the untyped sets' IF_<condition> nodes test the same conditions
    rows += [Node("IF_" + name, getattr(c, "IF_" + name), "branch", "JNC", k)
             for name, k in conditions.items()]  # fmt: skip
    rows += [Node(f"ADF{k + 1}", getattr(c, f"ADF{k + 1}"), "adf", "CALL", k) for k in range(4)]
    rows += [
        Node("ADD", c.ADD, "bin", "ADD"),
        Node("SUBTRACT", c.SUBTRACT, "bin", "SUB"),
        Node("IFXGT", c.IFXGT, "branch_t", "JNC", codes.C_X_GT),
        Node("IFYGT", c.IFYGT, "branch_t", "JNC", codes.C_Y_GT),
        Node("IF", c.IF, "if"),
        Node("IF_NUMBER", c.IF_NUMBER, "if"),
        Node("IFGTZ", c.IFGTZ, "ifgtz", "JNGTZ"),
        Node("DO_TWO", c.DO_TWO, "do", "", 2),
        Node("DO_THREE", c.DO_THREE, "do", "", 3),
        Node("STORE_IN_REGISTER", c.STORE_IN_REGISTER, "store", "STORE"),
        Node("RECALL_REGISTER", c.RECALL_REGISTER, "recall", "RECALL"),
        Node("DISTANCE_IN_DIRECTION", c.DISTANCE_IN_DIRECTION, "walld", "WALLD"),
        Node("PUSH_TARGET_POSITION", c.PUSH_TARGET_POSITION, "target", "PUSH_TARGET"),
        Node("TARGET_POSITION", c.TARGET_POSITION, "target", "CELL_TARGET"),
        Node("X_GT", c.X_GT, "xygt", "COND", codes.C_X_GT),
        Node("Y_GT", c.Y_GT, "xygt", "COND", codes.C_Y_GT),
        Node("CLOSE", c.CLOSE, "unary", "CLOSE_CELL"),
        Node("PUSH_IHB", c.PUSH_IHB, "unary", "PUSH_CELL", codes.IHB),
        Node("PUSH_IWG", c.PUSH_IWG, "unary", "PUSH_CELL", codes.IWG),
        Node("DISTANCE_TO", c.DISTANCE_TO, "unary", "DIST_CELL"),
        Node("TURN_TO", c.TURN_TO, "unary", "TURN_TO_CELL"),
        Node("MOVE_TO", c.MOVE_TO, "unary", "ACT_CELL"),
        Node("NOT", c.NOT, "unary", "NOT"),
        Node("GTZ", c.GTZ, "unary", "GTZ"),
        Node("AND", c.AND, "andor", "ANDJ"),
        Node("OR", c.OR, "andor", "ORJ"),
    ]
    return {row.name: row for row in rows}


NODES = _rows()
"""Node name -> :class:`Node`, for every node of every set (the float constant aside)."""
