"""The node table agrees with the primitive sets and with both lowerings."""

import numpy as np
import pytest

from soldier_deap.engine import batch, lower
from soldier_deap.programs import closures, nodes, sets
from soldier_deap.programs.parse import parse_program

SET_NAMES = sorted(sets.PRIMITIVE_SETS)

# the children a shape has (parameter types first), as a set's signature must give them
CHILDREN = {
    "leaf": lambda row: 0,
    "cond": lambda row: 0,
    "adf": lambda row: 0,
    "bin": lambda row: 2,
    "branch": lambda row: 2,
    "branch_t": lambda row: 3,
    "if": lambda row: 3,
    "ifgtz": lambda row: 3,
    "do": lambda row: 1 + row.operand,
    "store": lambda row: 2,
    "recall": lambda row: 1,
    "walld": lambda row: 1,
    "target": lambda row: 2,
    "xygt": lambda row: 1,
    "unary": lambda row: 1,
    "andor": lambda row: 2,
    "return": lambda row: 5,
}
PARAMETERS = {  # the parameter types a shape's first children are
    "branch_t": (sets.Threshold,),
    "do": (sets.Mode,),
    "store": (sets.StoreRegister,),
    "recall": (sets.Register,),
    "walld": (sets.Direction,),
    "target": (sets.Direction, sets.Distance),
    "xygt": (sets.Threshold,),
}


def test_shapes_cover_the_rows_and_the_lowering():
    assert set(CHILDREN) == set(nodes.SHAPES)
    assert set(batch._KINDS) == set(nodes.SHAPES)
    for row in nodes.NODES.values():
        assert row.shape in nodes.SHAPES, row
        assert row.op == "" or row.op in lower.OPCODES, row


@pytest.mark.parametrize("set_name", SET_NAMES)
def test_every_node_of_a_set_has_a_row_that_fits_its_signature(set_name):
    pset = sets.make_pset(set_name)
    for name, (args, _ret) in pset.nodes.items():
        row = nodes.NODES[name]
        assert len(args) == CHILDREN[row.shape](row), (set_name, name, args)
        expected = PARAMETERS.get(row.shape, ())
        assert tuple(args[: len(expected)]) == expected, (set_name, name, args)
        # the other children are behaviour, never parameters
        assert not set(args[len(expected) :]) & set(sets.PARAMETER_TYPES), (set_name, name)
        assert pset.mapping[name].name == name


def test_every_row_is_a_node_of_some_set_and_runs_its_closure():
    used = set().union(*(sets.make_pset(name).nodes for name in SET_NAMES))
    assert set(nodes.NODES) == used
    for name, row in nodes.NODES.items():
        # the closure is the one the reference semantics name after the node
        assert row.build is getattr(closures, name), name


@pytest.mark.parametrize("set_name", SET_NAMES)
def test_the_sets_register_the_tables_closures(set_name):
    pset = sets.make_pset(set_name)
    for name in pset.nodes:
        assert pset.context[name] is nodes.NODES[name].build, (set_name, name)


@pytest.mark.parametrize(
    ("set_name", "line", "ops"),
    [
        # a row's opcode and operand are what the lowering emits for it
        ("stack", "RETURN(TURN_TO_IWG, 0.0, 0.0, 0.0, 0.0)", [("TURN_TO", 1), ("END", 0)]),
        ("typed", "RETURN(MOVE_TO(TOP_IHB), 0.0, 0.0, 0.0, 0.0)",
         [("CELL_TOP", 0), ("ACT_CELL", 0), ("END", 0)]),
        ("typed", "RETURN(IF(NOT(WE_SEE_EACH_OTHER), SHOOT, NOTHING), 0.0, 0.0, 0.0, 0.0)",
         [("COND", 4), ("NOT", 0), ("JF", 5), ("ACT", 6), ("JMP", 6), ("ACT", 0), ("END", 0)]),
    ],
)  # fmt: skip
def test_rows_lower_to_their_opcode_and_operand(set_name, line, ops):
    pset = sets.get_pset(set_name)
    tree = parse_program(line, pset)
    lowered = lower.lower(tree)
    main = lowered.code[: len(ops)]
    assert [(lower.OPCODE_NAMES[op], a) for op, a, _, _ in main.tolist()] == ops
    (again,) = batch.lower_many([tree])
    assert np.array_equal(again.code, lowered.code)
