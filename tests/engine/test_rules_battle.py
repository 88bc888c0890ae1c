"""The reference engine against RULES.md section 5, A battle: placement, steps, shots, hearing, end.

Each test is named for the rule it checks; situations are pictures (see
:mod:`tests.engine.situations`).
"""

import math

import pytest

from soldier_deap import codes
from soldier_deap.engine.reference import Battle
from soldier_deap.rng import BattleStream
from soldier_deap.rules import DEFAULT_RULES, Rules

from .situations import (
    ALWAYS_HIT,
    NE,
    NEVER_HIT,
    NW,
    QUIET,
    ROW,
    E,
    N,
    S,
    ScriptedStream,
    W,
    arena_of,
    cell,
    compiled,
    hit_p,
    paper,
    scene,
    use,
    value,
    xy,
)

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


# == Section 5: the end =======================================================


def test_a_battle_with_both_alive_after_rules_steps_is_a_draw():
    arena = paper()
    rules = Rules(steps=7)
    record = Battle([compiled("0.0")], arena, rules, seed=2, index=9).play()
    assert record.draw and not record.win and not record.loss
    assert record.steps == 7 and record.cells == 1 and not record.found
    assert record.hits_given == record.hits_taken == 0
