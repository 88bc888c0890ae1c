"""The reference engine against RULES.md section 5, A battle: the moves and the moving flag.

Each test is named for the rule it checks; situations are pictures (see
:mod:`tests.engine.situations`).
"""

import math

import pytest

from soldier_deap import codes

from .situations import (
    NE,
    NO_CELL,
    NW,
    OPEN,
    SE,
    SW,
    N,
    ScriptedStream,
    W,
    cell,
    hit_p,
    scene,
    use,
    xy,
)

# == Section 5: moves ========================================================


@pytest.mark.parametrize(
    "facing, moves",
    [
        (N, {"FORWARD": (0, -1), "BACKWARD": (0, 1), "LEFT": (-1, 0), "RIGHT": (1, 0)}),
        (NE, {"FORWARD": (1, -1), "BACKWARD": (-1, 1), "LEFT": (-1, -1), "RIGHT": (1, 1)}),
        (W, {"FORWARD": (-1, 0), "BACKWARD": (1, 0), "LEFT": (0, 1), "RIGHT": (0, -1)}),
        (SW, {"FORWARD": (-1, 1), "BACKWARD": (1, -1), "LEFT": (1, 1), "RIGHT": (-1, -1)}),
    ],
)
def test_moves_go_ahead_behind_left_right_of_the_facing(facing, moves):
    for move, (dx, dy) in moves.items():
        b = scene(OPEN, good=facing, main=f"MOVE_{move}")
        b.step()
        assert xy(b, b.good.cell) == (4 + dx, 3 + dy), move
        assert b.good.facing == facing


def test_a_move_into_a_wall_is_illegal():
    b = scene(OPEN, good=N, main="MOVE_FORWARD")
    b.good.cell = cell(b, 4, 1)
    event = b.step()
    assert xy(b, b.good.cell) == (4, 1) and not event["moved"]


def test_a_move_into_the_other_soldiers_cell_is_illegal():
    b = scene(OPEN, good=N, bad=N, main="MOVE_FORWARD")
    b.bad.cell = cell(b, 4, 2)
    b.step()
    assert xy(b, b.good.cell) == (4, 3)


def test_a_diagonal_move_between_two_walls_is_illegal_one_wall_does_not_stop_it():
    two_walls = """
    b....
    .#...
    .g#..
    .....
    """
    one_wall = """
    b....
    .....
    .g#..
    .....
    """
    for facing, move in [(NE, "MOVE_FORWARD"), (SW, "MOVE_BACKWARD"), (NW, "MOVE_RIGHT")]:
        b = scene(two_walls, good=facing, main=move)  # NE from (2,3): walls (2,2) and (3,3)
        assert not b.step()["moved"] and xy(b, b.good.cell) == (2, 3)
        b = scene(one_wall, good=facing, main=move)
        b.step()
        assert xy(b, b.good.cell) == (3, 2)
    b = scene(two_walls, good=SE, main="MOVE_BACKWARD")
    b.good.cell = cell(b, 3, 2)  # NW from (3,2): corners (2,2) wall and (3,1) floor
    b.step()
    assert xy(b, b.good.cell) == (2, 1)


def test_undo_move_returns_to_the_cell_left_on_the_last_move_that_happened():
    b = scene(OPEN, good=N, main="MOVE_FORWARD")
    b.step()  # (4,3) -> (4,2)
    b.step()  # (4,2) -> (4,1)
    b.step()  # into the wall: does not happen
    assert xy(b, b.good.cell) == (4, 1)
    use(b, "UNDO_MOVE")
    b.step()
    assert xy(b, b.good.cell) == (4, 2)
    b.step()  # the undo was the last move that happened: it left (4,1)
    assert xy(b, b.good.cell) == (4, 1)
    assert b.good.facing == N


def test_undo_move_without_a_move_that_happened_does_nothing():
    b = scene(OPEN, good=N, main="UNDO_MOVE")
    event = b.step()
    assert xy(b, b.good.cell) == (4, 3) and not event["moved"]
    use(b, "MOVE_FORWARD")
    b.good.cell = cell(b, 4, 1)
    b.step()  # illegal: still no move that happened
    use(b, "UNDO_MOVE")
    b.step()
    assert xy(b, b.good.cell) == (4, 1)


# The bad soldier b (1,5) faces NE and sees the good soldier g (4,3).
WATCHED = """
.......
......#
...g...
.......
b......
"""


def _watched(main, pset="stack", injured=False):
    b = scene(WATCHED, good=N, bad=NE, main=main, pset=pset)
    b.good.health = codes.INJURED if injured else codes.HEALTHY
    b.good.last_left = cell(b, 4, 4)
    assert b.bad_sees()
    return b


MOVES = [
    ("MOVE_FORWARD", "stack", (4, 2)),
    ("MOVE_BACKWARD", "stack", (4, 4)),
    ("MOVE_LEFT", "stack", (3, 3)),
    ("MOVE_RIGHT", "stack", (5, 3)),
    ("UNDO_MOVE", "stack", (4, 4)),
    ("DO_TWO(0, PUSH_TARGET_POSITION(2, 1), MOVE_TO_IWG)", "stack", (5, 3)),
    ("DO_TWO(0, PUSH_MY_POSITION, DO_TWO(0, TURN_AROUND, MOVE_TO_IHB))", "stack", (4, 3)),
    ("MOVE_TO(TARGET_POSITION(4, 1))", "typed", (4, 4)),
]


@pytest.mark.parametrize("main, pset, target", MOVES)
def test_a_moving_target_is_hit_with_p_times_0_6(main, pset, target):
    b = _watched(main, pset)
    p = hit_p(b.arena.distance(b.bad.cell, b.good.cell))
    moving = target != (4, 3)
    b.stream = ScriptedStream([1.01 * 0.6 * p])
    event = b.step()
    assert event["bad_hit"] is not moving
    assert xy(b, b.good.cell) == target
    b = _watched(main, pset)
    b.stream = ScriptedStream([0.99 * 0.6 * p])
    assert b.step()["bad_hit"]


@pytest.mark.parametrize(
    "main, setup",
    [
        ("SHOOT", None),
        ("0.0", None),
        ("NOTHING", "typed"),
        ("MOVE_FORWARD", "wall"),
        ("MOVE_BACKWARD", "soldier"),
        ("UNDO_MOVE", "no move"),
        ("MOVE_TO_IWG", None),
        ("MOVE_TO(MY_POSITION)", "typed"),
    ],
)
def test_a_soldier_is_not_moving_when_its_action_is_no_legal_move(main, setup):
    b = _watched(main, "typed" if setup == "typed" else "stack")
    if setup == "wall":
        b.good.cell = cell(b, 4, 1)
    elif setup == "soldier":
        b.bad.cell = cell(b, 4, 4)
        b.bad.facing = N
    elif setup == "no move":
        b.good.last_left = NO_CELL
    assert b.bad_sees()
    start = b.good.cell
    p = hit_p(b.arena.distance(b.bad.cell, b.good.cell))
    b.stream = ScriptedStream([0.999] * b.good_sees() + [1.01 * 0.6 * p])
    event = b.step()
    assert event["bad_hit"] and b.good.cell == start


def test_the_moving_flag_holds_even_when_the_good_soldier_dies_that_step():
    p = hit_p(math.sqrt(13))
    b = _watched("MOVE_FORWARD", injured=True)
    b.stream = ScriptedStream([0.99 * 0.6 * p])
    record = b.play()
    assert record.loss and record.steps == 1
    assert xy(b, b.good.cell) == (4, 3)  # a dead soldier does not make its move
    assert record.cells == 1
    b = _watched("MOVE_FORWARD", injured=True)
    b.stream = ScriptedStream([1.01 * 0.6 * p])  # missed: the factor was applied
    b.step()
    assert b.good.health == codes.INJURED and xy(b, b.good.cell) == (4, 2)
