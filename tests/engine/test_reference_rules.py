"""The reference engine against RULES.md sections 4-8, on small hand-made situations.

Each test is named for the rule it checks. Situations are drawn as pictures
(see :mod:`tests.engine.situations`): ``g`` is the good soldier, ``b`` the bad
one, other lower-case letters are marks; the picture's top-left is ``x = 1,
y = 1``. Preconditions about sight are asserted, so a test whose picture does
not show what it means fails loudly rather than passing by accident.
"""

import math
from collections import deque

import numpy as np
import pytest

from soldier_deap import codes
from soldier_deap.engine.reference import Battle, play_reference
from soldier_deap.programs.parse import ProgramSyntaxError, parse_program
from soldier_deap.programs.sets import get_pset
from soldier_deap.records import Outcomes
from soldier_deap.rng import BattleStream
from soldier_deap.rules import DEFAULT_RULES, Rules
from soldier_deap.scores import Tally, points_fitness, staged_fitness

from .situations import (
    ALWAYS_HIT,
    NE,
    NEVER_HIT,
    NO_CELL,
    NW,
    SE,
    SW,
    E,
    N,
    S,
    ScriptedStream,
    W,
    arena_of,
    cell,
    compiled,
    evaluate,
    hit_p,
    paper,
    scene,
    typed_value,
    use,
    value,
    xy,
)

# The good soldier g (3,4) faces north towards the bad soldier b (3,2), two cells away.
FACING_PAIR = """
.....
..b..
.....
..g..
.#...
"""

# Neither soldier sees the other with good facing N; facing N, b sees no cell at all.
QUIET = """
.....b.
.g.....
.......
...#...
.......
"""

# g (2,3) and b (5,3) on one row, distance 3.
ROW = """
.......
.......
.g..b..
.......
...#...
"""


def top(stack):
    return stack[-1] if stack else NO_CELL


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


# == Section 5: placement ===================================================


def test_placement_puts_the_good_soldier_out_of_sight_of_the_bad():
    arena = paper()
    facings = set()
    for index in range(300):
        b = Battle([compiled("0.0")], arena, seed=11, index=index)
        assert b.good.cell != b.bad.cell
        assert not arena.los[b.good.cell, b.bad.cell]
        assert 0 <= b.good.cell < arena.n and 0 <= b.bad.cell < arena.n
        facings.update({("good", b.good.facing), ("bad", b.bad.facing)})
    assert facings == {(who, f) for who in ("good", "bad") for f in range(1, 9)}


def test_placement_is_fixed_by_seed_and_battle_index():
    arena = paper()

    def placed(seed, index):
        b = Battle([compiled("0.0")], arena, seed=seed, index=index)
        return b.good.cell, b.good.facing, b.bad.cell, b.bad.facing

    assert placed(5, 7) == placed(5, 7)
    assert len({placed(5, i) for i in range(20)}) > 15
    assert len({placed(s, 7) for s in range(20)}) > 15


def test_placement_draws_bad_cell_bad_facing_good_cell_good_facing_in_that_order():
    arena = paper()
    for index in range(40):
        b = Battle([compiled("0.0")], arena, seed=3, index=index)
        s = BattleStream(3, index)
        bad_cell = s.below(arena.n)
        hidden = [c for c in range(arena.n) if c != bad_cell and not arena.los[bad_cell, c]]
        assert hidden  # every paper cell has a hidden cell: no redraw
        bad_facing = 1 + s.below(8)
        good_cell = hidden[s.below(len(hidden))]
        good_facing = 1 + s.below(8)
        assert (b.bad.cell, b.bad.facing, b.good.cell, b.good.facing) == (
            bad_cell,
            bad_facing,
            good_cell,
            good_facing,
        )
        assert b.stream.draws == 4


def test_placement_draws_the_bad_cell_again_when_it_has_no_hidden_cell():
    # The corner (1,1) of this L sees every other floor cell.
    arena, marks = arena_of(
        """
        c....
        .####
        .####
        .####
        """
    )
    corner = marks["c"]
    assert all(arena.los[corner, c] for c in range(arena.n) if c != corner)
    redrawn = 0
    for index in range(60):
        s = BattleStream(0, index)
        draws = [s.below(arena.n)]
        while draws[-1] == corner:
            draws.append(s.below(arena.n))
        b = Battle([compiled("0.0")], arena, seed=0, index=index)
        assert b.bad.cell == draws[-1] != corner
        assert not arena.los[b.good.cell, b.bad.cell] and b.good.cell != b.bad.cell
        assert b.stream.draws == len(draws) + 3
        redrawn += len(draws) > 1
    assert redrawn > 0


# == Section 5: a step, the decide phase =====================================


def test_first_action_reached_ends_the_run():
    b = scene(
        QUIET,
        good=E,
        main="DO_THREE(0, STORE_IN_REGISTER(3, 1.0), MOVE_FORWARD, STORE_IN_REGISTER(4, 1.0))",
    )
    event = b.step()
    assert event["action"] == "MOVE_FORWARD"
    assert b.good.registers[3] == 1.0 and b.good.registers[4] == 0.0
    use(b, "DO_TWO(0, MOVE_BACKWARD, SHOOT)")
    assert b.step()["action"] == "MOVE_BACKWARD"


def test_an_action_inside_an_adf_body_ends_the_whole_run():
    line = (
        "RETURN(DO_TWO(0, ADF1, STORE_IN_REGISTER(3, 1.0)), "
        "DO_THREE(0, STORE_IN_REGISTER(4, 2.0), SHOOT, STORE_IN_REGISTER(5, 1.0)), 0.0, 0.0, 0.0)"
    )
    b = scene(QUIET, main=line)
    assert b.step()["action"] == "SHOOT"
    assert b.good.registers[3:6] == [0.0, 2.0, 0.0]


def test_a_run_that_reaches_no_action_chooses_nothing():
    b = scene(QUIET, good=N, main="TURN_RIGHT")
    start = b.good.cell
    draws = b.stream.draws
    event = b.step()
    assert event["action"] == "NOTHING"
    assert b.good.cell == start and b.good.facing == NE
    assert b.stream.draws == draws
    assert not event["good_shot"]


def test_turns_take_effect_at_once_and_any_number_of_them():
    b = scene(
        QUIET,
        good=N,
        main="DO_THREE(0, TURN_RIGHT, TURN_RIGHT, STORE_IN_REGISTER(3, MY_DIRECTION))",
    )
    b.step()
    assert b.good.facing == E and b.good.registers[3] == float(E)


def test_children_run_left_to_right():
    b = scene(QUIET)
    assert value(b, "ADD(STORE_IN_REGISTER(3, 1.0), STORE_IN_REGISTER(3, 2.0))") == 3.0
    assert b.good.registers[3] == 2.0
    assert value(b, "SUBTRACT(STORE_IN_REGISTER(4, 5.0), RECALL_REGISTER(4))") == 0.0
    assert value(b, "DO_TWO(0, TURN_RIGHT, STORE_IN_REGISTER(5, MY_DIRECTION))") == float(NE)


# == Section 5: shoot ========================================================


def test_shots_use_the_facings_after_this_steps_turns():
    b = scene(ROW, good=W, bad=E, main="DO_TWO(0, TURN_AROUND, SHOOT)", rules=ALWAYS_HIT)
    assert not b.good_sees()
    event = b.step()
    assert event["good_hit"] and b.bad.health == codes.INJURED


def test_shots_use_the_cells_at_the_start_of_the_step():
    picture = """
    .......
    .......
    ...#...
    ..g....
    b......
    """
    b = scene(picture, good=E, bad=N, main="MOVE_FORWARD", rules=ALWAYS_HIT)
    assert b.bad_sees()
    assert not b.arena.sees[N - 1, b.bad.cell, cell(b, 4, 4)]  # where it goes, it is unseen
    event = b.step()
    assert xy(b, b.good.cell) == (4, 4)
    assert event["bad_hit"] and b.good.health == codes.INJURED


def test_a_shot_hits_with_probability_p_strictly_below():
    picture = "\n".join(["." * 19, "g" + "." * 18, "." * 19, "." * 9 + "#" + "." * 8 + "b"])
    for dx, dy in [(1, 0), (1, 1), (3, 0), (5, 2), (12, 0), (18, 1)]:
        d = math.hypot(dx, dy)
        p = hit_p(d)
        assert p == DEFAULT_RULES.hit_probability(d, False, False)
        for u, hits in [(p * (1 - 1e-9), True), (p, False)]:
            b = scene(picture, good=E, bad=E, main="SHOOT")
            b.good.cell, b.bad.cell = cell(b, 1, 2), cell(b, 1 + dx, 2 + dy)
            assert b.good_sees() and not b.bad_sees()
            b.stream = ScriptedStream([u])
            assert b.step()["good_hit"] is hits
            assert b.stream.calls == ["uniform"]


def test_hit_probability_has_a_floor():
    rules = Rules(hit_slope=0.5)
    for u, hits in [(0.0999, True), (0.1, False)]:
        b = scene(ROW, good=E, bad=E, main="SHOOT", rules=rules)  # 0.9 - 1.5 < 0.1
        b.stream = ScriptedStream([u])
        assert b.step()["good_hit"] is hits


@pytest.mark.parametrize("shooter", ["good", "bad"])
def test_an_injured_shooter_hits_with_p_times_0_6(shooter):
    p = hit_p(3.0)
    for u, injured, hits in [
        (0.99 * 0.6 * p, True, True),
        (1.01 * 0.6 * p, True, False),
        (1.01 * 0.6 * p, False, True),
    ]:
        b = scene(ROW, good=E if shooter == "good" else S, bad=W if shooter == "bad" else E)
        use(b, "SHOOT" if shooter == "good" else "0.0")
        getattr(b, shooter).health = codes.INJURED if injured else codes.HEALTHY
        b.stream = ScriptedStream([u])
        event = b.step()
        assert event[f"{shooter}_hit"] is hits
        assert b.stream.calls == ["uniform"]


def test_injured_means_the_shooters_health_at_the_start_of_the_step():
    p = hit_p(3.0)
    b = scene(ROW, good=E, bad=W, main="SHOOT")
    # both hit; each roll is above p * 0.6, so neither may count the other's hit
    b.stream = ScriptedStream([0.8 * p, 0.8 * p])
    event = b.step()
    assert event["good_hit"] and event["bad_hit"]
    assert b.good.health == b.bad.health == codes.INJURED


def test_both_shots_are_resolved_at_once_good_roll_first():
    for rolls, good_hit, bad_hit in [([0.0, 0.999], True, False), ([0.999, 0.0], False, True)]:
        b = scene(ROW, good=E, bad=W, main="SHOOT")
        b.stream = ScriptedStream(rolls)
        event = b.step()
        assert (event["good_hit"], event["bad_hit"]) == (good_hit, bad_hit)
        assert b.stream.calls == ["uniform", "uniform"]


def test_both_can_die_in_the_same_step_a_dying_soldier_still_fires():
    b = scene(ROW, good=E, bad=W, main="SHOOT", rules=ALWAYS_HIT)
    b.good.health = b.bad.health = codes.INJURED
    record = b.play()
    assert record.win and record.loss and not record.draw
    assert record.steps == 1
    assert record.hits_given == record.hits_taken == 2


def test_a_shot_at_a_target_it_cannot_see_draws_no_random_number():
    b = scene(QUIET, good=N, bad=E, main="SHOOT")
    assert not b.good_sees() and not b.bad_sees()
    draws = b.stream.draws
    event = b.step()
    assert event["good_shot"] and not event["good_hit"]
    assert b.stream.draws == draws
    # a shooter that sees draws exactly one number
    b = scene(ROW, good=E, bad=E, main="SHOOT")
    draws = b.stream.draws
    b.step()
    assert b.stream.draws == draws + 1


def test_two_hits_kill_and_the_battle_ends_in_that_step():
    b = scene(ROW, good=E, bad=E, main="SHOOT", rules=ALWAYS_HIT)
    b.step()
    assert b.bad.health == codes.INJURED and b.good.hurt_it
    record = b.play()  # it turns to the shot and fires back: both hit
    assert record.win and not record.loss and record.steps == 2 and b.t == 2
    assert record.hits_given == 2 and record.hits_taken == 1 and not record.perfect


# == Section 5: moves ========================================================

# g (4,3) in an open room.
OPEN = """
b......
.......
...g...
.......
.....#.
"""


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


# == Section 5: hear ==========================================================


def test_good_hears_the_shot_from_its_cell_after_this_steps_move():
    picture = """
    .....
    .bg..
    .....
    .#...
    .....
    """
    b = scene(picture, good=N, bad=E, main="MOVE_BACKWARD", rules=NEVER_HIT)
    assert b.bad_sees()
    assert b.arena.toward[b.good.cell, b.bad.cell] == W
    b.step()
    assert xy(b, b.good.cell) == (3, 3)
    assert b.good.heard_step == 1 and b.good.heard_direction == NW


# == Section 6: the bad soldier ==============================================


def test_bad_turns_to_the_shot_of_the_step_before_even_if_it_cannot_see_that_cell():
    picture = """
    .......
    .b.#.g.
    .......
    """
    b = scene(picture, good=W, bad=N, main="SHOOT")
    assert not b.arena.los[b.good.cell, b.bad.cell]
    draws = b.stream.draws
    b.step()
    assert b.bad.facing == N  # it hears now and turns when it next decides
    use(b, "0.0")
    event = b.step()
    assert b.bad.facing == E and not event["bad_shot"]
    b.bad.facing = N
    b.step()
    assert b.bad.facing == N  # no shot in the step before: it does not turn
    assert b.stream.draws == draws


def test_bad_turns_to_the_shot_then_shoots_when_it_sees():
    picture = """
    .......
    .b...g.
    ...#...
    """
    b = scene(picture, good=W, bad=W, main="SHOOT", rules=NEVER_HIT)
    assert b.good_sees() and not b.bad_sees()
    event = b.step()
    assert event["good_shot"] and not event["bad_shot"]
    use(b, "0.0")
    event = b.step()
    assert b.bad.facing == E and event["bad_shot"]
    assert b.good.heard_step == 2 and b.good.heard_direction == W
    assert b.bad.cell == b.marks["b"]


def test_the_bad_soldier_fires_whenever_it_sees_and_is_never_moving():
    b = scene(ROW, good=E, bad=W, main="SHOOT", rules=NEVER_HIT)
    events = [b.step() for _ in range(5)]
    assert all(e["bad_shot"] for e in events)
    p = hit_p(3.0)
    b = scene(ROW, good=E, bad=E, main="SHOOT")
    b.stream = ScriptedStream([1.01 * 0.6 * p])  # no moving factor on a shot at the bad soldier
    assert b.step()["good_hit"]


def test_the_bad_soldier_never_moves():
    arena = paper()
    walker = "IFGTZ(TURN_LEFT, SHOOT, IFGTZ(DISTANCE_IN_DIRECTION(0), MOVE_FORWARD, TURN_RIGHT))"
    program = compiled(walker, "plain")
    for index in range(5):
        b = Battle([program], arena, seed=1, index=index)
        start = b.bad.cell
        record = b.play()
        assert b.bad.cell == start
        assert record.cells >= 1


# == Section 5: the end =======================================================


def test_a_battle_with_both_alive_after_rules_steps_is_a_draw():
    arena = paper()
    rules = Rules(steps=7)
    record = Battle([compiled("0.0")], arena, rules, seed=2, index=9).play()
    assert record.draw and not record.win and not record.loss
    assert record.steps == 7 and record.cells == 1 and not record.found
    assert record.hits_given == record.hits_taken == 0


# == Section 7: Table 1 =======================================================


def test_add_and_subtract():
    b = scene(QUIET)
    assert value(b, "ADD(2.5, 4.0)") == 6.5
    assert value(b, "SUBTRACT(2.5, 4.0)") == -1.5


def test_value_returns_its_constant():
    assert value(scene(QUIET), "12.75") == 12.75


def test_ifgtz_takes_child_2_when_child_1_is_greater_than_zero_else_child_3():
    b = scene(QUIET)
    assert value(b, "IFGTZ(0.5, 1.0, 2.0)") == 1.0
    assert value(b, "IFGTZ(0.0, 1.0, 2.0)") == 2.0
    assert value(b, "IFGTZ(-3.0, 1.0, 2.0)") == 2.0
    value(b, "IFGTZ(1.0, STORE_IN_REGISTER(3, 1.0), STORE_IN_REGISTER(4, 1.0))")
    assert b.good.registers[3:5] == [1.0, 0.0]  # only the branch taken runs


@pytest.mark.parametrize(
    "node, setup, true",
    [
        ("IF_I_AM_HURT", {"health": codes.INJURED}, True),
        ("IF_I_AM_HURT", {}, False),
        ("IF_I_CAN_SEE_IT", {}, True),
        ("IF_I_CAN_SEE_IT", {"good": S}, False),
        ("IF_I_HAVE_SEEN_IT", {"seen": True, "good": S}, True),
        ("IF_I_HAVE_SEEN_IT", {}, False),
        ("IF_I_HAVE_HURT_IT", {"hurt_it": True}, True),
        ("IF_I_HAVE_HURT_IT", {}, False),
        ("IF_WE_SEE_EACH_OTHER", {"bad": S}, True),
        ("IF_WE_SEE_EACH_OTHER", {}, False),
        ("IF_WE_SEE_EACH_OTHER", {"bad": S, "good": S}, False),
    ],
)
def test_condition_nodes_take_child_1_when_true_else_child_2(node, setup, true):
    b = scene(FACING_PAIR, good=setup.get("good", N), bad=setup.get("bad", N))
    b.good.health = setup.get("health", codes.HEALTHY)
    b.good.seen = setup.get("seen", False)
    b.good.hurt_it = setup.get("hurt_it", False)
    assert value(b, f"{node}(1.0, 2.0)") == (1.0 if true else 2.0)
    typed = node[3:]
    assert typed_value(b, f"IF_NUMBER({typed}, 1.0, 2.0)") == (1.0 if true else 2.0)


def test_condition_flags_come_from_the_battle():
    b = scene(FACING_PAIR, good=N, bad=S, main="SHOOT", rules=ALWAYS_HIT)
    assert value(b, "IF_I_HAVE_SEEN_IT(1.0, 2.0)") == 2.0
    b.step()
    assert b.good.health == codes.INJURED
    for node in ("IF_I_AM_HURT", "IF_I_HAVE_SEEN_IT", "IF_I_HAVE_HURT_IT"):
        assert value(b, f"{node}(1.0, 2.0)") == 1.0


@pytest.mark.parametrize("register", [3, 4, 5, 6, 7])
def test_store_in_register_stores_and_returns_the_childs_value(register):
    b = scene(QUIET)
    assert value(b, f"STORE_IN_REGISTER({register}, 3.25)") == 3.25
    assert b.good.registers[register] == 3.25
    assert value(b, f"RECALL_REGISTER({register})") == 3.25


@pytest.mark.parametrize("register", [0, 1, 2])
def test_registers_r0_r2_are_read_only(register):
    for pset in ("plain", "stack", "typed"):
        with pytest.raises(ProgramSyntaxError):
            parse_program(
                f"RETURN(STORE_IN_REGISTER({register}, 1.0), 0.0, 0.0, 0.0, 0.0)", get_pset(pset)
            )


def test_my_x_pos_my_y_pos_my_direction():
    b = scene(OPEN, good=SW)
    assert value(b, "MY_X_POS") == 4.0
    assert value(b, "MY_Y_POS") == 3.0
    assert value(b, "MY_DIRECTION") == float(SW)


# g (2,2), b (5,2) on its eastward ray; (3,3)->(4,4) squeezes between walls (4,3) and (3,4).
RAYS = """
.........
.g..b....
...#.....
..#......
.........
"""


@pytest.mark.parametrize(
    "facing, expected",
    [
        (E, [7, 3, 3, 1, 1, 1, 1, 1]),  # E SE S SW W NW N NE
        (S, [3, 1, 1, 1, 1, 1, 7, 3]),  # S SW W NW N NE E SE
    ],
)
def test_distance_in_direction_counts_floor_cells_before_the_first_wall(facing, expected):
    b = scene(RAYS, good=facing)
    got = [value(b, f"DISTANCE_IN_DIRECTION({r})") for r in range(8)]
    assert got == [float(v) for v in expected]
    b.good.cell = cell(b, 1, 2)
    b.good.facing = W
    assert value(b, "DISTANCE_IN_DIRECTION(0)") == 0.0


@pytest.mark.parametrize(
    "node, start, facing, sees",
    [
        ("TURN_LEFT", E, NE, 1.0),
        ("TURN_LEFT", N, NW, 1.0),
        ("TURN_LEFT", NW, W, 0.0),
        ("TURN_RIGHT", W, NW, 1.0),
        ("TURN_RIGHT", NE, E, 0.0),
        ("TURN_AROUND", S, N, 1.0),
        ("TURN_AROUND", SE, NW, 1.0),
        ("TURN_AROUND", N, S, 0.0),
    ],
)
def test_turn_nodes_turn_and_return_1_only_if_they_now_see(node, start, facing, sees):
    b = scene(FACING_PAIR, good=start)
    assert value(b, node) == sees
    assert b.good.facing == facing
    assert b.good.seen is (sees == 1.0)
    assert typed_value(scene(FACING_PAIR, good=start), node) == sees


def test_recall_register_reads_r0_r1_as_zero_until_the_enemy_is_seen():
    b = scene(FACING_PAIR, good=S, bad=E)
    for r in range(8):
        assert value(b, f"RECALL_REGISTER({r})") == 0.0
    b.good.facing = N
    value(b, "DO_TWO(0, TURN_LEFT, TURN_RIGHT)")
    assert [value(b, f"RECALL_REGISTER({r})") for r in range(3)] == [3.0, 2.0, float(E)]


@pytest.mark.parametrize("k", [1, 2, 3, 4])
def test_adf_k_evaluates_the_k_plus_1th_child_of_the_root(k):
    b = scene(QUIET)
    line = f"RETURN(ADF{k}, 1.0, 2.0, 3.0, 4.0)"
    assert value(b, line) == float(k)
    typed = f"RETURN(DO_TWO(0, STORE_IN_REGISTER(3, ADF{k}), NOTHING), 1.0, 2.0, 3.0, 4.0)"
    assert evaluate(b, typed, "typed") == (None, "NOTHING")
    assert b.good.registers[3] == float(k)


def test_adf_body_runs_at_each_call():
    b = scene(QUIET)
    line = (
        "RETURN(ADD(ADF1, ADF1), STORE_IN_REGISTER(3, ADD(RECALL_REGISTER(3), 1.0)), 0.0, 0.0, 0.0)"
    )
    assert value(b, line) == 3.0
    assert b.good.registers[3] == 2.0


def test_an_adf_call_inside_an_adf_body_is_replaced_by_value_0():
    b = scene(QUIET)
    assert value(b, "RETURN(ADF1, ADD(ADF2, 1.0), 5.0, 0.0, 0.0)") == 1.0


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


def _safe_by_hand(arena, me, enemy):
    los = arena.los
    best = None
    for c in range(arena.n):
        if c == enemy or los[enemy, c] or not (c == me or los[me, c]):
            continue
        x, y = arena.xy(c)
        mx, my = arena.xy(me)
        key = ((x - mx) ** 2 + (y - my) ** 2, y, x)
        if best is None or key < best[0]:
            best = (key, c)
    return NO_CELL if best is None else best[1]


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


# Seen from b (3,2), the cells (2,4) and (4,4) beside g (3,4) are hidden behind the walls.
SAFE_TIE_X = """
.....
..b..
.#.#.
..g..
.....
"""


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
            expected = _safe_by_hand(arena, me, enemy)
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
    safe = _safe_by_hand(b.arena, me, enemy)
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


# == Section 8: the battle record and its scores ==============================


def test_the_record_counts_the_cells_stood_on_including_the_first():
    # g (2,2) walks east to x = 6, then goes back and forth between x = 5 and 6
    main = "IFXGT(5, UNDO_MOVE, MOVE_FORWARD)"
    b = scene(QUIET, good=E, main=main, rules=Rules(steps=12))
    record = b.play()
    assert record.cells == 5 and record.steps == 12 and record.draw


def test_the_record_of_a_perfect_win():
    b = scene(ROW, good=E, bad=E, main="SHOOT", rules=ALWAYS_HIT)
    b.bad.health = codes.INJURED
    record = b.play()
    assert record.found and record.win and not record.loss and record.perfect
    assert (record.hits_given, record.hits_taken, record.steps, record.cells) == (2, 0, 1, 1)
    tally = Tally.from_outcomes(Outcomes.from_records([record]))
    assert points_fitness(tally) == 10 + 50 + 50 + 50 + 0.5 * 99


def test_a_battle_in_which_both_die_scores_a_win_and_a_loss():
    b = scene(ROW, good=E, bad=W, main="SHOOT", rules=ALWAYS_HIT)
    b.good.health = b.bad.health = codes.INJURED
    record = b.play()
    tally = Tally.from_outcomes(Outcomes.from_records([record]))
    assert tally.wins == tally.losses == 1 and tally.perfect == 0
    assert points_fitness(tally) == 10 + 50 + 50 + 0.5 * 99 - 15 - 80


def test_staged_fitness_of_played_battles():
    won = scene(ROW, good=E, bad=E, main="SHOOT", rules=ALWAYS_HIT)
    won.bad.health = codes.INJURED
    idle = Battle([compiled("0.0")], paper(), seed=0, index=1)
    records = [won.play(), idle.play()]
    assert not records[1].found
    tally = Tally.from_outcomes(Outcomes.from_records(records))
    assert staged_fitness(tally) == (1, 0.5)
    tally = Tally.from_outcomes(Outcomes.from_records([records[0]] * 3))
    f2 = 5 * 3 + 3 + 2 * 3 + 1.0
    assert staged_fitness(tally) == (3, 300 * 3 + 100 * 3 + 10 * 3 + f2)


# == Section 11: the stream of a battle =======================================


def test_a_battle_replays_exactly_and_battles_split_any_way():
    arena = paper()
    pset = get_pset("stack")
    line = "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(1, TURN_LEFT, MOVE_FORWARD)), 0.0, 0.0, 0.0, 0.0)"
    tree = parse_program(line, pset)
    first = play_reference(tree, pset, arena, seed=9, battles=12, trajectory=True)
    again = play_reference(tree, pset, arena, seed=9, battles=range(6, 12), trajectory=True)
    assert [r.battle for r in first] == list(range(12))
    assert first[6:] == again
    assert play_reference(tree, pset, arena, seed=9, battles=12, trajectory=True) == first
    assert play_reference(tree, pset, arena, seed=10, battles=12, trajectory=True) != first
