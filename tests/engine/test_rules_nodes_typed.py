"""The reference engine against RULES.md section 7, Programs: the strongly typed set.

Each test is named for the rule it checks; situations are pictures (see
:mod:`tests.engine.situations`).
"""

from .situations import (
    FACING_PAIR,
    NE,
    OPEN,
    QUIET,
    SAFE_TIE_X,
    SW,
    E,
    N,
    S,
    ScriptedStream,
    W,
    cell,
    evaluate,
    safe_by_hand,
    scene,
    typed_value,
    xy,
)

# == The typed set ============================================================


def test_typed_if_chooses_the_action_of_its_condition():
    b = scene(FACING_PAIR, good=N)
    assert evaluate(b, "IF(I_CAN_SEE_IT, SHOOT, MOVE_FORWARD)", "typed") == (None, "SHOOT")
    assert evaluate(b, "IF(NOT(I_CAN_SEE_IT), SHOOT, MOVE_FORWARD)", "typed") == (
        None,
        "MOVE_FORWARD",
    )
    assert evaluate(b, "IFGTZ(-1.0, SHOOT, UNDO_MOVE)", "typed") == (None, "UNDO_MOVE")


def test_typed_and_or_evaluate_their_second_child_only_when_needed():
    b = scene(FACING_PAIR, good=S)  # does not see the enemy
    evaluate(b, "IF(AND(I_CAN_SEE_IT, GTZ(TURN_RIGHT)), SHOOT, NOTHING)", "typed")
    assert b.good.facing == S
    evaluate(b, "IF(OR(I_CAN_SEE_IT, GTZ(TURN_RIGHT)), SHOOT, NOTHING)", "typed")
    assert b.good.facing == SW
    evaluate(b, "IF(OR(GTZ(1.0), GTZ(TURN_RIGHT)), SHOOT, NOTHING)", "typed")
    assert b.good.facing == SW
    evaluate(b, "IF(AND(GTZ(1.0), GTZ(TURN_RIGHT)), SHOOT, NOTHING)", "typed")
    assert b.good.facing == W
    assert evaluate(b, "IF(OR(I_CAN_SEE_IT, GTZ(1.0)), SHOOT, NOTHING)", "typed")[1] == "SHOOT"
    assert evaluate(b, "IF(AND(GTZ(1.0), GTZ(0.0)), SHOOT, NOTHING)", "typed")[1] == "NOTHING"


def test_typed_do_nodes_run_the_numbers_then_the_action():
    b = scene(OPEN, good=N)
    assert evaluate(b, "DO_TWO(0, TURN_RIGHT, MOVE_FORWARD)", "typed") == (None, "MOVE_FORWARD")
    assert b.good.facing == NE
    b.stream = ScriptedStream(belows=[0])  # runs the first child only: a number, no action
    assert evaluate(b, "DO_THREE(1, TURN_RIGHT, TURN_RIGHT, SHOOT)", "typed")[1] is None
    assert b.good.facing == E and b.stream.calls == [("below", 3)]
    b = scene(OPEN, good=N, main="DO_TWO(1, TURN_RIGHT, SHOOT)", pset="typed")
    b.stream = ScriptedStream(belows=[0])
    assert b.step()["action"] == "NOTHING"


def test_typed_cell_nodes():
    b = scene(SAFE_TIE_X, good=N)
    me, enemy = b.good.cell, b.bad.cell
    assert typed_value(b, "DISTANCE_TO(MY_POSITION)") == 0.0
    typed_value(b, "PUSH_IHB(ENEMY_POSITION)")  # never seen: no cell, nothing pushed
    assert b.good.ihb == []
    typed_value(b, "TURN_LEFT")  # a look: it sees the enemy
    typed_value(b, "PUSH_IHB(ENEMY_POSITION)")
    typed_value(b, "PUSH_IHB(MY_POSITION)")
    assert b.good.ihb == [enemy, me]
    typed_value(b, "PUSH_IWG(TOP_IHB)")
    assert b.good.iwg == [me]
    assert typed_value(b, "DISTANCE_TO(ENEMY_POSITION)") == 2.0
    assert typed_value(b, "IF_NUMBER(CLOSE(MY_POSITION), 1.0, 2.0)") == 1.0
    assert typed_value(b, "IF_NUMBER(CLOSE(ENEMY_POSITION), 1.0, 2.0)") == 2.0
    safe = safe_by_hand(b.arena, me, enemy)
    assert xy(b, safe) == (2, 4)
    assert typed_value(b, "PUSH_SAFE_POSITION") == 0.0
    typed_value(b, "PUSH_IWG(SAFE_POSITION)")
    assert b.good.iwg == [me, safe, safe]


def test_typed_move_to_steps_towards_its_cell_and_nowhere_for_no_cell():
    b = scene(OPEN, good=E, main="MOVE_TO(TARGET_POSITION(0, 3))", pset="typed")
    b.step()
    assert xy(b, b.good.cell) == (5, 2) and b.good.facing == E
    b = scene(OPEN, good=E, main="MOVE_TO(ENEMY_POSITION)", pset="typed")
    event = b.step()
    assert not event["moved"] and xy(b, b.good.cell) == (4, 3)
    b = scene(OPEN, good=E, main="MOVE_TO_IWG", pset="typed")
    b.good.iwg = [cell(b, 4, 5)]
    b.step()
    assert xy(b, b.good.cell) == (5, 4)  # SE, S and SW start shortest paths: SE is lowest


def test_typed_nothing_is_an_action_that_does_nothing():
    b = scene(QUIET, main="NOTHING", pset="typed")
    start = b.good.cell
    event = b.step()
    assert event["action"] == "NOTHING" and b.good.cell == start
