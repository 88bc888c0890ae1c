import builtins
import random

import pytest

from soldier_deap.programs import sets
from soldier_deap.programs.parse import ProgramSyntaxError, parse_program
from soldier_deap.rules import Rules

EXAMPLE = (
    "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT, MOVE_FORWARD))),"
    " 0.0, 0.0, 0.0, 0.0)"
)
BODIES = ", 0.0, 0.0, 0.0, 0.0)"


@pytest.fixture(autouse=True)
def no_eval(monkeypatch):
    """Loading a behaviour line must never evaluate it as Python."""

    def refuse(*args, **kwargs):
        raise AssertionError("eval was called")

    monkeypatch.setattr(builtins, "eval", refuse)


@pytest.mark.parametrize("name", sorted(sets.PRIMITIVE_SETS))
def test_random_trees_round_trip_exactly(name):
    pset = sets.make_pset(name)
    rng = random.Random(4)
    for _ in range(300):
        tree = sets.gen_program(pset, 1, 7, rng=rng)
        line = str(tree)
        parsed = parse_program(line, pset)
        assert str(parsed) == line
        assert [n.name for n in parsed] == [n.name for n in tree]
        assert [getattr(n, "value", None) for n in parsed] == [
            getattr(n, "value", None) for n in tree
        ]


def test_rules_example_parses_in_the_stack_set_and_not_in_the_plain_set():
    assert str(parse_program(EXAMPLE, sets.make_stack_set())) == EXAMPLE
    with pytest.raises(ProgramSyntaxError, match="unknown node 'DO_TWO' in the plain set"):
        parse_program(EXAMPLE, sets.make_plain_set())


def test_spaces_final_newline_and_crlf_are_accepted():
    pset = sets.make_stack_set()
    messy = "  RETURN ( IF_I_CAN_SEE_IT(SHOOT ,DO_TWO( 0,TURN_LEFT , IF_I_CAN_SEE_IT(SHOOT, "
    messy += "MOVE_FORWARD) )) ,0.0,0.0, 0.0 ,0.0 ) \r\n"
    assert str(parse_program(messy, pset)) == EXAMPLE
    assert str(parse_program(EXAMPLE + "\n", pset)) == EXAMPLE


def test_float_literals_keep_their_value_and_canonical_form():
    pset = sets.make_plain_set()
    tree = parse_program("RETURN(ADD(12.75, -2.5), 1e-05, 3., .5, 2E3)", pset)
    assert str(tree) == "RETURN(ADD(12.75, -2.5), 1e-05, 3.0, 0.5, 2000.0)"


def test_adf_calls_in_adf_bodies_are_repaired_when_loaded():
    pset = sets.make_plain_set()
    tree = parse_program("RETURN(ADF2, ADD(ADF1, 1.0), ADF3, 0.0, 0.0)", pset)
    assert str(tree) == "RETURN(ADF2, ADD(0.0, 1.0), 0.0, 0.0, 0.0)"


BAD_LINES = [
    ("RETURN(FOO" + BODIES, 8, "unknown node 'FOO'"),
    ("RETURN(ADD(1.0)" + BODIES, 15, "'ADD' needs 2 children, found 1"),
    ("RETURN(ADD(1.0, 2.0, 3.0)" + BODIES, 20, "'ADD' needs 2 children, found more"),
    ("RETURN(ADD" + BODIES, 8, "'ADD' needs 2 children"),
    ("RETURN(SHOOT(1.0)" + BODIES, 13, "'SHOOT' takes no children"),
    (
        "RETURN(STORE_IN_REGISTER(2, 1.0)" + BODIES,
        26,
        "StoreRegister parameter 2 out of range 3..7",
    ),
    ("RETURN(RECALL_REGISTER(8)" + BODIES, 24, "Register parameter 8 out of range 0..7"),
    ("RETURN(DISTANCE_IN_DIRECTION(8)" + BODIES, 30, "Direction parameter 8 out of range 0..7"),
    ("RETURN(IFXGT(0, SHOOT, SHOOT)" + BODIES, 14, "Threshold parameter 0 out of range 1..20"),
    ("RETURN(IFYGT(21, SHOOT, SHOOT)" + BODIES, 14, "Threshold parameter 21 out of range"),
    ("RETURN(PUSH_TARGET_POSITION(1, 20)" + BODIES, 32, "Distance parameter 20 out of range 1..19"),
    ("RETURN(DO_TWO(2, SHOOT, SHOOT)" + BODIES, 15, "Mode parameter 2 out of range 0..1"),
    ("RETURN(DO_TWO(1.0, SHOOT, SHOOT)" + BODIES, 15, "must be an integer literal"),
    ("RETURN(DO_TWO(SHOOT, SHOOT, SHOOT)" + BODIES, 15, "expected an integer Mode parameter"),
    ("RETURN(3" + BODIES, 8, "integer 3 where a number is needed"),
    ("RETURN(1.2.3" + BODIES, 8, "malformed number '1.2.3'"),
    ("RETURN(1e" + BODIES, 8, "malformed number '1e'"),
    ("RETURN(nan" + BODIES, 8, "nan and inf are not allowed"),
    ("RETURN(inf" + BODIES, 8, "nan and inf are not allowed"),
    ("RETURN(1e999" + BODIES, 8, "not finite"),
    ("RETURN(RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0)" + BODIES, 8, "gives a Program where a number"),
    ("SHOOT", 1, "a program starts with RETURN"),
    ("RETURN(SHOOT" + BODIES + " SHOOT", 35, "unexpected 'SHOOT' after the end"),
    ("RETURN(SHOOT, 0.0, 0.0, 0.0", 28, "needs 5 children, found 4"),
    ("RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0", 33, "expected ')' to close RETURN"),
    ("RETURN(__import__('os').system('true')" + BODIES, 8, "unknown node '__import__'"),
    ("RETURN(SHOOT; 0.0, 0.0, 0.0, 0.0)", 13, "unexpected character ';'"),
    ("", 1, "empty program"),
]


@pytest.mark.parametrize(("line", "column", "message"), BAD_LINES)
def test_bad_lines_give_an_error_naming_the_column(line, column, message):
    with pytest.raises(ProgramSyntaxError) as info:
        parse_program(line, sets.make_stack_set())
    assert message in str(info.value)
    assert info.value.column == column
    assert str(info.value).startswith(f"<program>:{column}: ")


def test_errors_can_name_the_file_and_line():
    with pytest.raises(ProgramSyntaxError) as info:
        parse_program("RETURN(FOO" + BODIES, sets.make_plain_set())
    located = info.value.located("best.txt", 3)
    assert str(located) == "best.txt:3:8: unknown node 'FOO' in the plain set"


def test_typed_set_checks_types_of_children():
    pset = sets.make_typed_set()
    ok = "RETURN(IF(I_CAN_SEE_IT, SHOOT, MOVE_TO(SAFE_POSITION)), 0.0, 0.0, 0.0, 0.0)"
    assert str(parse_program(ok, pset)) == ok
    with pytest.raises(ProgramSyntaxError, match="'MY_X_POS' gives a number where a Bool"):
        parse_program("RETURN(IF(MY_X_POS, SHOOT, SHOOT)" + BODIES, pset)
    with pytest.raises(ProgramSyntaxError, match="constant 1.0 where a Action is needed"):
        parse_program("RETURN(1.0" + BODIES, pset)


def test_a_tree_beyond_the_limits_is_refused():
    pset = sets.make_plain_set(Rules(max_height=4))
    deep = "RETURN(ADD(ADD(ADD(ADD(1.0, 1.0), 1.0), 1.0), 1.0)" + BODIES
    with pytest.raises(ProgramSyntaxError, match="height 5, more than the limit 4"):
        parse_program(deep, pset)
    wide = "RETURN(" + "ADD(1.0, " * 1000 + "1.0" + ")" * 1000 + BODIES
    with pytest.raises(ProgramSyntaxError, match="nodes, more than the limit 2000"):
        parse_program(wide, sets.make_plain_set(Rules(max_height=2000)))


@pytest.mark.parametrize("name", sorted(sets.PRIMITIVE_SETS))
def test_the_quick_and_the_careful_reader_build_the_same_nodes(name):
    from soldier_deap.programs.parse import _careful_nodes, _fast_nodes

    pset = sets.make_pset(name)
    rng = random.Random(12)
    for _ in range(200):
        line = str(sets.gen_program(pset, 1, 7, rng=rng))
        fast = _fast_nodes(line, pset)
        assert fast is not None
        careful = _careful_nodes(line, pset)
        assert [(n.name, getattr(n, "value", None)) for n in fast] == [
            (n.name, getattr(n, "value", None)) for n in careful
        ]
    for line, _, _ in BAD_LINES:
        assert _fast_nodes(line, sets.make_stack_set()) is None
