"""The reference engine against RULES.md section 7, Programs: Table 2, the stack-enhanced set.

Each test is named for the rule it checks; situations are pictures (see
:mod:`tests.engine.situations`).
"""

import math
from collections import deque

import numpy as np
import pytest

from soldier_deap import codes
from soldier_deap.engine.reference import Battle
from soldier_deap.rng import BattleStream

from .situations import (
    FACING_PAIR,
    NE,
    NEVER_HIT,
    NO_CELL,
    NW,
    OPEN,
    QUIET,
    RAYS,
    SAFE_TIE_X,
    SE,
    E,
    N,
    S,
    ScriptedStream,
    W,
    cell,
    compiled,
    paper,
    safe_by_hand,
    scene,
    typed_value,
    value,
    xy,
)

# == Section 7: Table 2 =======================================================


def test_do_mode_0_runs_all_children_in_order_and_returns_the_largest():
    b = scene(QUIET)
    three = (
        "DO_THREE(0, STORE_IN_REGISTER(3, 1.0), STORE_IN_REGISTER(4, 5.0),"
        " STORE_IN_REGISTER(5, 2.0))"
    )
    assert value(b, three) == 5.0
    assert b.good.registers[3:6] == [1.0, 5.0, 2.0]
    assert value(b, "DO_TWO(0, STORE_IN_REGISTER(6, 1.0), STORE_IN_REGISTER(6, 2.0))") == 2.0
    assert b.good.registers[6] == 2.0
    assert value(b, "DO_TWO(0, 7.0, -1.0)") == 7.0
    draws = b.stream.draws
    value(b, "DO_TWO(0, 1.0, 2.0)")
    assert b.stream.draws == draws


def test_do_mode_1_runs_one_child_chosen_by_one_draw():
    three = (
        "DO_THREE(1, STORE_IN_REGISTER(3, 1.0), STORE_IN_REGISTER(4, 1.0),"
        " STORE_IN_REGISTER(5, 1.0))"
    )
    b = scene(QUIET)
    b.stream = ScriptedStream(belows=[1])
    assert value(b, three) == 1.0
    assert b.good.registers[3:6] == [0.0, 1.0, 0.0]
    assert b.stream.calls == [("below", 3)]
    b = scene(QUIET)
    chosen = set()
    for _ in range(40):
        clone = BattleStream(0, 0)
        clone.state = b.stream.state
        expected = clone.below(2)
        draws = b.stream.draws
        got = value(b, "DO_TWO(1, 10.0, 20.0)")
        assert got == (10.0, 20.0)[expected]
        assert b.stream.draws == draws + 1
        chosen.add(got)
    assert chosen == {10.0, 20.0}
    draws = b.stream.draws
    value(b, "IFGTZ(-1.0, DO_TWO(1, 1.0, 2.0), 0.0)")
    assert b.stream.draws == draws  # a DO node not reached draws nothing


def test_do_choices_are_drawn_in_a_step_after_placement():
    b = scene(QUIET, main="DO_TWO(1, TURN_LEFT, TURN_RIGHT)", seed=4, index=2)
    s = BattleStream(4, 2)
    for _ in range(b.stream.draws):
        s.next_u64()
    facing = b.good.facing
    b.step()
    assert b.good.facing == (NW if s.below(2) == 0 else NE)
    assert facing == N


def test_ifxgt_and_ifygt_take_child_1_when_strictly_greater():
    b = scene(OPEN)  # g at (4,3)
    assert value(b, "IFXGT(3, 1.0, 2.0)") == 1.0
    assert value(b, "IFXGT(4, 1.0, 2.0)") == 2.0
    assert value(b, "IFYGT(2, 1.0, 2.0)") == 1.0
    assert value(b, "IFYGT(3, 1.0, 2.0)") == 2.0
    assert typed_value(b, "IF_NUMBER(X_GT(3), 1.0, 2.0)") == 1.0
    assert typed_value(b, "IF_NUMBER(X_GT(4), 1.0, 2.0)") == 2.0
    assert typed_value(b, "IF_NUMBER(Y_GT(2), 1.0, 2.0)") == 1.0
    assert typed_value(b, "IF_NUMBER(Y_GT(3), 1.0, 2.0)") == 2.0


@pytest.mark.parametrize("stack", ["iwg", "ihb"])
def test_if_close_takes_child_1_when_the_top_is_nearer_than_2(stack):
    node = f"IF_{stack.upper()}_CLOSE(1.0, 2.0)"
    typed = f"IF_NUMBER({stack.upper()}_CLOSE, 1.0, 2.0)"
    b = scene(OPEN)  # g at (4,3)
    assert value(b, node) == 2.0  # empty
    assert typed_value(b, typed) == 2.0
    for (dx, dy), close in [((0, 0), True), ((1, 0), True), ((1, 1), True), ((2, 0), False)]:
        setattr(b.good, stack, [cell(b, 4 + dx, 3 + dy)])
        assert value(b, node) == (1.0 if close else 2.0)
        assert typed_value(b, typed) == (1.0 if close else 2.0)
    setattr(b.good, stack, [cell(b, 4, 3), cell(b, 4, 5)])  # only the top counts
    assert value(b, node) == 2.0
    setattr(b.good, stack, [cell(b, 1, 1), cell(b, 3, 2)])
    assert value(b, node) == 1.0


def test_push_my_position_pushes_my_cell_onto_ihb():
    b = scene(OPEN)
    assert value(b, "PUSH_MY_POSITION") == 0.0
    assert b.good.ihb == [b.good.cell] and b.good.iwg == []


@pytest.mark.parametrize(
    "start, facing, relative, distance, expected",
    [
        ((2, 2), E, 0, 3, (5, 2)),  # onto the other soldier's cell: it does not stop the ray
        ((2, 2), E, 0, 19, (9, 2)),  # the last floor cell before the wall
        ((2, 2), S, 1, 5, (1, 3)),
        ((2, 2), S, 7, 2, (4, 4)),  # a squeeze does not stop the ray
        ((2, 2), S, 7, 9, (5, 5)),
        ((1, 2), W, 0, 4, (1, 2)),  # wall adjacent: my own cell
        ((2, 2), N, 2, 1, (3, 2)),
    ],
)
def test_push_target_position_pushes_the_ray_cell_onto_iwg(
    start, facing, relative, distance, expected
):
    b = scene(RAYS, good=facing)
    b.good.cell = cell(b, *start)
    assert value(b, f"PUSH_TARGET_POSITION({relative}, {distance})") == 0.0
    assert [xy(b, c) for c in b.good.iwg] == [expected] and b.good.ihb == []
    typed_value(b, f"PUSH_IWG(TARGET_POSITION({relative}, {distance}))")
    assert [xy(b, c) for c in b.good.iwg] == [expected, expected]


def test_distance_to_ihb_and_iwg_is_euclidean_to_the_top_and_0_when_empty():
    b = scene(OPEN)  # g at (4,3)
    assert value(b, "DISTANCE_TO_IHB") == 0.0 and value(b, "DISTANCE_TO_IWG") == 0.0
    b.good.ihb = [cell(b, 1, 1), cell(b, 7, 5)]
    b.good.iwg = [cell(b, 4, 1)]
    assert value(b, "DISTANCE_TO_IHB") == pytest.approx(math.sqrt(13))
    assert value(b, "DISTANCE_TO_IWG") == 2.0
    assert typed_value(b, "DISTANCE_TO_IHB") == pytest.approx(math.sqrt(13))
    assert typed_value(b, "DISTANCE_TO(TOP_IWG)") == 2.0
    assert typed_value(b, "DISTANCE_TO(ENEMY_POSITION)") == 0.0


def _seen_at(b, me, enemy):
    b.good.cell, b.bad.cell = me, enemy
    b.good.seen, b.good.enemy_cell = True, enemy
    b.good.iwg = []


def test_push_safe_position_pushes_nothing_before_the_enemy_was_seen():
    b = scene(QUIET)
    assert value(b, "PUSH_SAFE_POSITION") == 0.0
    assert b.good.iwg == []
    typed_value(b, "PUSH_IWG(SAFE_POSITION)")
    assert b.good.iwg == []


def test_push_safe_position_pushes_the_nearest_hidden_cell_it_can_see():
    b = scene(SAFE_TIE_X)
    assert b.arena.los[b.good.cell, b.bad.cell]
    _seen_at(b, b.good.cell, b.bad.cell)
    value(b, "PUSH_SAFE_POSITION")
    assert [xy(b, c) for c in b.good.iwg] == [(2, 4)]  # (2,4) and (4,4) tie: smaller x


def test_push_safe_position_ties_go_to_the_smaller_y_then_x():
    b = scene(
        """
        .....
        ..#..
        b..g.
        ..#..
        .....
        """
    )
    _seen_at(b, b.good.cell, b.bad.cell)
    value(b, "PUSH_SAFE_POSITION")
    assert [xy(b, c) for c in b.good.iwg] == [(4, 2)]  # (4,2) and (4,4) tie: smaller y


def test_push_safe_position_may_push_my_own_cell():
    b = scene(
        """
        .....
        b#g..
        .....
        """
    )
    _seen_at(b, b.good.cell, b.bad.cell)
    value(b, "PUSH_SAFE_POSITION")
    assert b.good.iwg == [b.good.cell]


def test_push_safe_position_pushes_nothing_when_no_cell_is_safe():
    b = scene(
        """
        b...g
        .####
        .####
        """,
        good=W,
        bad=S,
        main="PUSH_SAFE_POSITION",
        rules=NEVER_HIT,
    )
    b.step()
    assert b.good.seen and b.good.iwg == []


def test_push_safe_position_agrees_with_the_rule_on_every_pair_of_a_map():
    b = scene(
        """
        g.....#..
        ..#......
        ....##...
        .#.......
        ......#.b
        """
    )
    arena = b.arena
    pushed = 0
    for me in range(arena.n):
        for enemy in range(arena.n):
            if me == enemy:
                continue
            _seen_at(b, me, enemy)
            value(b, "PUSH_SAFE_POSITION")
            expected = safe_by_hand(arena, me, enemy)
            assert b.good.iwg == ([] if expected == NO_CELL else [expected])
            assert enemy not in b.good.iwg
            pushed += expected != NO_CELL
    assert pushed > 0


def test_turn_to_faces_the_stack_top():
    b = scene(OPEN, good=S)  # g at (4,3)
    for target, facing in [((6, 1), NE), ((4, 1), N), ((1, 3), W), ((5, 5), SE)]:
        b.good.iwg = [cell(b, *target)]
        b.good.ihb = [cell(b, *target)]
        b.good.facing = S
        assert value(b, "TURN_TO_IWG") == float(b.good_sees())
        assert b.good.facing == facing
        b.good.facing = S
        value(b, "TURN_TO_IHB")
        assert b.good.facing == facing
        b.good.facing = S
        typed_value(b, "TURN_TO(TOP_IWG)")
        assert b.good.facing == facing


@pytest.mark.parametrize("node, pset", [("TURN_TO_IWG", "stack"), ("TURN_TO_IHB", "stack"),
                                        ("TURN_TO(TOP_IWG)", "typed"),
                                        ("TURN_TO(ENEMY_POSITION)", "typed")])  # fmt: skip
def test_turn_to_does_not_turn_when_empty_or_on_the_top_but_still_looks(node, pset):
    for stack in ([], "mine"):
        b = scene(FACING_PAIR, good=N, bad=E)
        if stack == "mine":
            b.good.iwg = [b.good.cell]
            b.good.ihb = [b.good.cell]
        assert not b.good.seen
        got = value(b, node) if pset == "stack" else typed_value(b, node)
        assert got == 1.0 and b.good.facing == N
        assert b.good.seen and b.good.registers[:3] == [3.0, 2.0, float(E)]


def _legal_by_hand(grid, x, y, d):
    dx, dy = codes.DX[d], codes.DY[d]
    if grid[y + dy, x + dx] != codes.FLOOR:
        return False
    return not (dx and dy and grid[y, x + dx] != codes.FLOOR and grid[y + dy, x] != codes.FLOOR)


def _first_step_by_hand(grid, start, goal):
    """The lowest direction of a first step of a shortest path, by breadth-first search."""
    dist = {goal: 0}
    queue = deque([goal])
    while queue:
        x, y = queue.popleft()
        for d in range(1, 9):
            if _legal_by_hand(grid, x, y, d):  # legal moves are symmetric
                nxt = (x + codes.DX[d], y + codes.DY[d])
                if nxt not in dist:
                    dist[nxt] = dist[(x, y)] + 1
                    queue.append(nxt)
    x, y = start
    for d in range(1, 9):
        nxt = (x + codes.DX[d], y + codes.DY[d])
        if _legal_by_hand(grid, x, y, d) and dist.get(nxt) == dist[start] - 1:
            return nxt
    raise AssertionError("no first step")


def test_move_to_steps_along_a_shortest_path_lowest_direction_first():
    b = scene(OPEN, good=S, main="MOVE_TO_IWG")  # g at (4,3)
    b.good.iwg = [cell(b, 7, 3)]
    b.step()
    assert xy(b, b.good.cell) == (5, 2)  # NE, E and SE all start a shortest path
    assert b.good.facing == S
    b.step()
    b.step()
    assert xy(b, b.good.cell) == (7, 3)


def test_move_to_never_squeezes_between_two_walls():
    b = scene(
        """
        b....
        .#c..
        .g#..
        .....
        """,
        good=N,
        main="MOVE_TO_IHB",
    )
    b.good.ihb = [b.marks["c"]]
    b.step()
    assert xy(b, b.good.cell) == (3, 4)  # NW (1,2) and SE (3,4) start paths of 3 moves


def test_move_to_agrees_with_a_breadth_first_search_on_paper():
    arena = paper()
    grid = np.asarray(arena.map.grid)
    rng = np.random.default_rng(7)
    program = compiled("MOVE_TO_IWG")
    for index in range(150):
        start, goal, bad = (int(c) for c in rng.choice(arena.n, 3, replace=False))
        b = Battle([program], arena, NEVER_HIT, seed=7, index=index)
        b.good.cell, b.good.iwg, b.bad.cell = start, [goal], bad
        expected = arena.cell(*_first_step_by_hand(grid, arena.xy(start), arena.xy(goal)))
        b.step()
        assert b.good.cell == (start if expected == bad else expected)


def test_move_to_does_not_move_when_empty_or_on_the_top():
    for stack in ([], "mine"):
        b = scene(OPEN, good=N, main="MOVE_TO_IWG")
        if stack:
            b.good.iwg = [b.good.cell]
        event = b.step()
        assert xy(b, b.good.cell) == (4, 3) and not event["moved"]
        assert event["action"] == "MOVE_TO_IWG"


def test_move_to_a_step_into_the_other_soldiers_cell_does_not_happen():
    b = scene(OPEN, good=N, bad=N, main="MOVE_TO_IHB")
    b.bad.cell = cell(b, 5, 2)
    b.good.ihb = [cell(b, 7, 1)]  # the path's first step NE is the bad soldier's cell
    event = b.step()
    assert xy(b, b.good.cell) == (4, 3) and not event["moved"]


@pytest.mark.parametrize("stack", ["ihb", "iwg"])
def test_pop_removes_the_top_and_does_nothing_when_empty(stack):
    b = scene(OPEN)
    cells = [cell(b, 1, 1), cell(b, 2, 1)]
    setattr(b.good, stack, list(cells))
    assert value(b, f"POP_{stack.upper()}") == 0.0
    assert getattr(b.good, stack) == cells[:1]
    value(b, f"POP_{stack.upper()}")
    value(b, f"POP_{stack.upper()}")
    assert getattr(b.good, stack) == []
    other = "iwg" if stack == "ihb" else "ihb"
    assert getattr(b.good, other) == []
