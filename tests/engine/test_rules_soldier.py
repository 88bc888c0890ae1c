"""The reference engine against RULES.md section 4, Soldiers: health, looks, registers, stacks.

Each test is named for the rule it checks; situations are pictures (see
:mod:`tests.engine.situations`).
"""

import pytest

from soldier_deap import codes
from soldier_deap.rules import Rules

from .situations import (
    FACING_PAIR,
    NEVER_HIT,
    NO_CELL,
    QUIET,
    E,
    N,
    S,
    W,
    cell,
    scene,
    use,
    value,
    xy,
)

# == Section 4: the soldiers ================================================


def test_soldiers_start_healthy_with_zero_registers_and_empty_stacks():
    b = scene(QUIET, rules=Rules(registers=12))
    good = b.good
    assert good.health == codes.HEALTHY and b.bad.health == codes.HEALTHY
    assert good.registers == [0.0] * 12
    assert good.ihb == [] and good.iwg == []
    assert not good.seen and not good.hurt_it
    assert good.last_left == NO_CELL


def test_mobility_is_not_compromised_when_injured():
    b = scene(QUIET, good=E, main="MOVE_FORWARD")
    b.good.health = codes.INJURED
    b.step()
    assert xy(b, b.good.cell) == (3, 2)


def test_look_at_run_start_sets_seen_and_writes_r0_r1_r2():
    picture = """
    .....
    ..b..
    .....
    .g...
    ..#..
    """
    b = scene(picture, good=N, bad=E)
    assert b.good_sees() and not b.bad_sees()
    assert b.good.registers[:3] == [0.0, 0.0, 0.0]
    assert value(b, "RECALL_REGISTER(0)") == 0.0
    b.step()
    assert b.good.seen
    assert b.good.registers[:3] == [3.0, 2.0, float(E)]
    assert value(b, "ADD(RECALL_REGISTER(0), RECALL_REGISTER(1))") == 5.0


def test_registers_r0_r2_hold_the_enemy_as_last_seen():
    picture = """
    .....
    ..b..
    .....
    .g...
    ..#..
    """
    b = scene(picture, good=N, bad=E, rules=NEVER_HIT)
    b.step()
    b.good.facing = S  # it no longer sees the enemy...
    b.bad.facing = W  # ...which has turned since
    b.step()
    assert b.good.seen
    assert b.good.registers[:3] == [3.0, 2.0, float(E)]
    b.good.facing = N
    b.step()
    assert b.good.registers[:3] == [3.0, 2.0, float(W)]


@pytest.mark.parametrize(
    "program, facing, pset, stack",
    [
        ("DO_TWO(0, TURN_LEFT, TURN_AROUND)", E, "stack", None),
        ("DO_TWO(0, TURN_RIGHT, TURN_AROUND)", W, "stack", None),
        ("DO_TWO(0, TURN_AROUND, TURN_AROUND)", S, "stack", None),
        ("DO_TWO(0, TURN_TO_IHB, TURN_AROUND)", S, "stack", "ihb"),
        ("DO_TWO(0, TURN_TO_IWG, TURN_AROUND)", S, "stack", "iwg"),
        ("DO_THREE(0, TURN_TO(TOP_IWG), TURN_AROUND, NOTHING)", S, "typed", "iwg"),
        ("DO_THREE(0, TURN_LEFT, TURN_AROUND, NOTHING)", E, "typed", None),
    ],
)
def test_good_soldier_looks_after_each_turn_node(program, facing, pset, stack):
    b = scene(FACING_PAIR, good=facing, bad=W, main=program, pset=pset)
    if stack:
        getattr(b.good, stack).append(b.bad.cell)
    assert not b.good_sees()
    b.step()
    assert not b.good_sees()  # it saw the enemy only in passing, after the first turn
    assert b.good.seen
    assert b.good.registers[:3] == [3.0, 2.0, float(W)]
    assert b.play().found


def test_good_soldier_does_not_look_after_a_move():
    picture = """
    .....
    b.#g.
    .....
    """
    b = scene(picture, good=W, bad=W, main="MOVE_LEFT")
    assert not b.good_sees()
    b.step()
    assert xy(b, b.good.cell) == (4, 3)
    assert b.good_sees()  # it sees the enemy now, but has not looked since the move
    assert not b.good.seen
    use(b, "0.0")
    b.step()
    assert b.good.seen


@pytest.mark.parametrize("stack_size", [3, 16])
def test_push_onto_a_full_stack_drops_its_oldest_cell(stack_size):
    picture = "\n".join(["g" + "." * 18, "." * 19, "." * 9 + "#" + "." * 8 + "b"])
    b = scene(picture, good=E, rules=Rules(stack_size=stack_size))
    b.good.cell = cell(b, 1, 1)
    pushes = stack_size + 1
    for k in range(1, pushes + 1):
        value(b, f"PUSH_TARGET_POSITION(0, {k})")
    assert [xy(b, c) for c in b.good.iwg] == [(1 + k, 1) for k in range(2, pushes + 1)]
    visited = []
    for k in range(pushes):
        b.good.cell = cell(b, 1 + k, 2)
        visited.append(b.good.cell)
        value(b, "PUSH_MY_POSITION")
    assert b.good.ihb == visited[1:]
