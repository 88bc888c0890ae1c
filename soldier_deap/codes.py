"""Constants and code tables shared by the arena, the programs and both engines.

Everything here is a plain integer or a tuple of them (and the ``Action``
enum that names the actions' numbers), so that the numba kernels can use the
same numbers as the readable reference engine.
"""

from enum import IntEnum

SIZE = 21
"""Cells on a side of every map (RULES section 1)."""

FLOOR = 0
WALL = 1
"""Codes of a map's grid array (``uint8``)."""

# Directions are numbered 1..8 clockwise from north, as MY_DIRECTION returns
# them (RULES section 2); index 0 is unused so that a direction is its own index.
DIRECTION_NAMES = ("", "N", "NE", "E", "SE", "S", "SW", "W", "NW")
DX = (0, 0, 1, 1, 1, 0, -1, -1, -1)
DY = (0, -1, -1, 0, 1, 1, 1, 0, -1)


def turn(direction, steps):
    """Return the direction ``steps`` eighths of a turn clockwise of ``direction``.

    ``direction`` is in 1..8; ``steps`` is any integer (negative turns left).
    """
    return (direction - 1 + steps) % 8 + 1


HEALTHY = 0
INJURED = 1
DEAD = 2
"""Health of a soldier: the number of hits it has taken (RULES section 4)."""


class Action(IntEnum):
    """The action a run of the program chose (RULES section 5).

    ``MOVE_TO_CELL`` is the typed set's MOVE_TO(cell): one path step to a given
    cell. ``SNEAK_UP`` is the ``typed-sneak`` set's step towards the enemy out of
    its sight (``docs/programs.md``). The module's constants below are the same
    numbers as plain ``int`` values, which the numba kernels compare with.
    """

    NOTHING = 0
    MOVE_FORWARD = 1
    MOVE_BACKWARD = 2
    MOVE_LEFT = 3
    MOVE_RIGHT = 4
    UNDO_MOVE = 5
    SHOOT = 6
    MOVE_TO_IHB = 7
    MOVE_TO_IWG = 8
    MOVE_TO_CELL = 9
    SNEAK_UP = 10


NOTHING = int(Action.NOTHING)
MOVE_FORWARD = int(Action.MOVE_FORWARD)
MOVE_BACKWARD = int(Action.MOVE_BACKWARD)
MOVE_LEFT = int(Action.MOVE_LEFT)
MOVE_RIGHT = int(Action.MOVE_RIGHT)
UNDO_MOVE = int(Action.UNDO_MOVE)
SHOOT = int(Action.SHOOT)
MOVE_TO_IHB = int(Action.MOVE_TO_IHB)
MOVE_TO_IWG = int(Action.MOVE_TO_IWG)
MOVE_TO_CELL = int(Action.MOVE_TO_CELL)
SNEAK_UP = int(Action.SNEAK_UP)

ACTION_NAMES = tuple(action.name for action in Action)
"""The actions' names, by number."""

# The relative direction (in eighths clockwise of the facing) of each
# facing-relative move.
MOVE_TURNS = {MOVE_FORWARD: 0, MOVE_RIGHT: 2, MOVE_BACKWARD: 4, MOVE_LEFT: 6}

# The conditions a branch, a typed condition or a threshold test reads (the operand
# of the bytecode's JNC and COND rows), and the two stacks of the stack nodes.
C_HURT, C_SEES, C_SEEN, C_HURT_IT, C_WE_SEE, C_IWG_CLOSE, C_IHB_CLOSE, C_X_GT, C_Y_GT = range(9)
C_CAN_SNEAK = 9  # I_CAN_SNEAK_UP (typed-stealth), IF_I_CAN_SNEAK_UP (stack-stealth)
IHB, IWG = 0, 1

NO_CELL = -1
"""A cell index that names no cell (empty stack top, no safe cell, ...)."""

RECENT_STEPS = 5
"""'Recently' of the contexts of RULES section 9: within the last 5 steps."""
