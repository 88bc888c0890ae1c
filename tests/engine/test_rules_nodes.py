"""The reference engine against RULES.md section 7, Programs: the root, the ADFs and Table 1.

Each test is named for the rule it checks; situations are pictures (see
:mod:`tests.engine.situations`).
"""

import pytest

from soldier_deap import codes
from soldier_deap.programs.parse import ProgramSyntaxError, parse_program
from soldier_deap.programs.sets import get_pset

from .situations import (
    ALWAYS_HIT,
    FACING_PAIR,
    NE,
    NW,
    OPEN,
    QUIET,
    RAYS,
    SE,
    SW,
    E,
    N,
    S,
    W,
    cell,
    evaluate,
    scene,
    typed_value,
    value,
)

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
