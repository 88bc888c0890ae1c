"""Lowering of trees to bytecode, node hit counts, and coverage of every opcode."""

import numpy as np
import pytest
from deap import gp

from soldier_deap.arena import get_arena
from soldier_deap.engine import batch as B
from soldier_deap.engine import lower as L
from soldier_deap.engine import pack as P
from soldier_deap.engine import play as fast
from soldier_deap.engine.reference import Battle
from soldier_deap.programs import closures, sets
from soldier_deap.rules import DEFAULT_RULES
from tests.engine.test_agreement import EXAMPLE, HAND_TREES, parse, size


def test_example_bytecode():
    tree = parse(EXAMPLE, sets.get_pset("stack"))
    assert L.disassemble(L.lower(tree)) == [
        "   0 JNC 1 0 3",  # IF_I_CAN_SEE_IT: on to row 3 when it does not see
        "   1 ACT 6 0 0",  # SHOOT
        "   2 JMP 9 0 0",
        "   3 TURN -1 0 0",  # DO_TWO(0, ...): TURN_LEFT, then the IF, then MAX
        "   4 JNC 1 0 7",
        "   5 ACT 6 0 0",
        "   6 JMP 8 0 0",
        "   7 ACT 1 0 0",  # MOVE_FORWARD
        "   8 MAX 0 0 0",
        "   9 END 0 0 0",
        "  10 CONST 0 0 0",  # the four ADF bodies, 0.0 each
        "  11 RET 0 0 0",
        "  12 CONST 1 0 0",
        "  13 RET 0 0 0",
        "  14 CONST 2 0 0",
        "  15 RET 0 0 0",
        "  16 CONST 3 0 0",
        "  17 RET 0 0 0",
    ]


def test_random_do_adf_and_parameters():
    line = (
        "RETURN(DO_THREE(1, ADF2, STORE_IN_REGISTER(4, MY_X_POS), PUSH_TARGET_POSITION(3, 7)), "
        "0.0, IFXGT(5, SHOOT, 2.5), 0.0, 0.0)"
    )
    tree = parse(line, sets.get_pset("stack"))
    low = L.lower(tree)
    assert L.disassemble(low) == [
        "   0 RAND 3 3 6",  # draws below(3): child 0 falls through, else rows 3 and 6
        "   1 CALL 10 0 0",  # ADF2's body is at row 10
        "   2 JMP 7 0 0",
        "   3 XPOS 0 0 0",
        "   4 STORE 4 0 0",
        "   5 JMP 7 0 0",
        "   6 PUSH_TARGET 3 7 0",
        "   7 END 0 0 0",
        "   8 CONST 0 0 0",
        "   9 RET 0 0 0",
        "  10 JNC 7 5 13",  # IFXGT(5, ...): x > 5
        "  11 ACT 6 0 0",
        "  12 JMP 14 0 0",
        "  13 CONST 1 0 0",
        "  14 RET 0 0 0",
        "  15 CONST 2 0 0",
        "  16 RET 0 0 0",
        "  17 CONST 3 0 0",
        "  18 RET 0 0 0",
    ]
    assert low.consts.tolist() == [0.0, 2.5, 0.0, 0.0]
    names = [node.name for node in tree]
    # parameters count as their parent: DO_THREE's mode, STORE's register, the push's two
    assert low.node_pc[names.index("DO_THREE") + 1] == 0
    store = names.index("STORE_IN_REGISTER")
    assert low.node_pc[store + 1] == low.node_pc[store] == 3
    push = names.index("PUSH_TARGET_POSITION")
    assert low.node_pc[push + 1] == low.node_pc[push + 2] == 6
    assert low.node_pc[0] == 0  # RETURN: once per run


def test_typed_booleans():
    line = (
        "RETURN(IF(AND(NOT(I_CAN_SEE_IT), OR(X_GT(3), CLOSE(TOP_IWG))), MOVE_TO(MY_POSITION), "
        "IF(Y_GT(4), SHOOT, NOTHING)), 0.0, 0.0, 0.0, 0.0)"
    )
    tree = parse(line, sets.get_pset("typed"))
    assert L.disassemble(L.lower(tree))[:16] == [
        "   0 COND 1 0 0",  # I_CAN_SEE_IT as a value
        "   1 NOT 0 0 0",
        "   2 ANDJ 7 0 0",  # false: AND's value is the first one, the OR is skipped
        "   3 COND 7 3 0",  # X_GT(3)
        "   4 ORJ 7 0 0",  # true: the OR's value is the first one
        "   5 CELL_TOP 1 0 0",  # TOP_IWG
        "   6 CLOSE_CELL 0 0 0",
        "   7 JF 11 0 0",
        "   8 CELL_MY 0 0 0",
        "   9 ACT_CELL 0 0 0",  # MOVE_TO(cell)
        "  10 JMP 15 0 0",
        "  11 JNC 8 4 14",  # a leaf test becomes the jump: Y_GT(4)
        "  12 ACT 6 0 0",
        "  13 JMP 15 0 0",
        "  14 ACT 0 0 0",  # NOTHING
        "  15 END 0 0 0",
    ]


def test_lowering_refuses_non_programs():
    pset = sets.get_pset("stack")
    tree = parse("RETURN(ADF1, ADF2, 0.0, 0.0, 0.0)", pset)
    adf1, adf2 = tree.searchSubtree(3).start, tree.searchSubtree(4).start
    tree[adf1], tree[adf2] = pset.mapping["ADF2"], pset.mapping["ADF1"]  # bodies call each other
    with pytest.raises(ValueError, match="cycle"):
        L.lower(tree)
    tree = parse("RETURN(RECALL_REGISTER(7), 0.0, 0.0, 0.0, 0.0)", pset)
    with pytest.raises(ValueError, match="register 7"):
        L.lower(tree, registers=6)
    with pytest.raises(ValueError, match="root"):
        L.lower(tree[1:2])


def test_pack_relocates_addresses_and_constants():
    pset = sets.get_pset("stack")
    a = L.lower(parse(EXAMPLE, pset))
    b = L.lower(parse("RETURN(IFGTZ(ADF1, 1.5, SHOOT), 2.5, 0.0, 0.0, 0.0)", pset))
    first = np.zeros(1), np.zeros(1)
    packed = P.pack([[a], [b]], [(0, 0, first[0], first[1], np.zeros(3, np.int32))] * 2)
    base = len(a.code)
    assert packed.gene_entry.tolist() == [0, base]
    assert packed.gene_start.tolist() == [0, 1, 2]
    np.testing.assert_array_equal(packed.code[:base], a.code)
    tail = packed.code[base:]
    assert tail[0].tolist() == [L.CALL, base + b.code[0, 1], 0, 0]
    assert tail[1].tolist() == [L.JNGTZ, base + b.code[1, 1], 0, 0]
    assert tail[2].tolist() == [L.CONST, len(a.consts) + b.code[2, 1], 0, 0]
    assert packed.consts[tail[2, 1]] == 1.5


def counting_program(tree, counts):
    """Compile ``tree`` like ``gp.compile`` does, with every node's closure counting its calls.

    Parameter nodes count with their parent; RETURN counts once per run.
    """

    def build(i):
        node = tree[i]
        if node.arity == 0:
            if node.name == sets.CONSTANT:
                value = float(node.value)
                inner = lambda b: value  # noqa: E731
            else:
                inner = getattr(closures, node.name)
            return counted([i], inner), i + 1
        args, mine, j = [], [i], i + 1
        for _ in range(node.arity):
            child = tree[j]
            if (
                child.arity == 0
                and isinstance(child.value, int)
                and child.ret in sets.PARAMETER_TYPES
            ):
                args.append(child.value)
                mine.append(j)
                j += 1
            else:
                built, j = build(j)
                args.append(built)
        return counted(mine, getattr(closures, node.name)(*args)), j

    def counted(nodes, inner):
        def call(b):
            for k in nodes:
                counts[k] += 1
            return inner(b)

        return call

    children, j = [], 1
    for _ in range(5):
        built, j = build(j)
        children.append(built)
    return closures.Program(counted([0], children[0]), tuple(children[1:]))


CASES = [(s, i) for s, lines in HAND_TREES.items() for i in range(len(lines))]


@pytest.mark.parametrize("set_name, i", CASES, ids=[f"{s}{i}" for s, i in CASES])
def test_hit_counts_equal_instrumented_reference(set_name, i):
    pset = sets.get_pset(set_name)
    tree = parse(HAND_TREES[set_name][i], pset)
    arena = get_arena("paper")
    battles = size(100, 20)
    expected = np.zeros(len(tree), dtype=np.int64)
    program = counting_program(tree, expected)
    for index in range(20, 20 + battles):
        Battle([program], arena, DEFAULT_RULES, seed=6, index=index).play()
    _, got = fast.play(tree, arena, seed=6, battles=battles, first_battle=20, hit_counts=True)
    assert got.dtype == np.int64 and got.shape == (len(tree),)
    np.testing.assert_array_equal(got, expected)
    assert got[0] > 0


def test_hit_counts_by_hand():
    """Turn left until it sees: RETURN and the IF run every step, MOVE_FORWARD on no step."""
    pset = sets.get_pset("stack")
    line = "RETURN(IF_I_CAN_SEE_IT(SHOOT, TURN_LEFT), 0.0, 0.0, 0.0, 0.0)"
    tree = parse(line, pset)
    outcomes, counts = fast.play(tree, get_arena("paper"), battles=50, hit_counts=True)
    steps = int(outcomes.steps.sum())
    assert counts[0] == counts[1] == steps  # RETURN, IF_I_CAN_SEE_IT
    assert counts[2] + counts[3] == steps  # SHOOT or TURN_LEFT, never both
    assert counts[4:].tolist() == [0, 0, 0, 0]  # the ADF bodies are never called


def test_every_opcode_is_reached():
    arena = get_arena("paper")
    reached = np.zeros(len(L.OPCODE_NAMES), dtype=bool)
    for set_name, lines in HAND_TREES.items():
        pset = sets.get_pset(set_name)
        packed = fast.prepare([parse(line, pset) for line in lines], arena, DEFAULT_RULES)
        _, rows = fast.run_pack(packed, arena, DEFAULT_RULES, 2, 0, 200, hit_counts=True)
        reached[np.unique(packed.code[rows > 0, 0])] = True
    missing = [L.OPCODE_NAMES[op] for op in np.flatnonzero(~reached)]
    assert not missing, f"opcodes never executed: {missing}"


@pytest.mark.parametrize("set_name", sorted(sets.PRIMITIVE_SETS))
def test_batch_lowering_equals_the_reference_lowering(set_name):
    import random

    pset = sets.get_pset(set_name)
    random.seed(23)
    trees = [sets.gen_program(pset, 1 + i % 3, 2 + i % 6) for i in range(size(300, 60))]
    trees += [parse(line, pset) for line in HAND_TREES[set_name]]
    for registers in (8, 5):
        expected = []
        for tree in trees:
            try:
                expected.append(L.lower(tree, registers))
            except ValueError:
                expected.append(None)
        valid = [t for t, e in zip(trees, expected, strict=True) if e is not None]
        got = iter(B.lower_many(valid, registers))
        for tree, want in zip(trees, expected, strict=True):
            if want is None:
                with pytest.raises(ValueError):
                    B.lower_many([tree], registers)
                continue
            have = next(got)
            assert L.disassemble(have) == L.disassemble(want), str(tree)
            assert have.code.dtype == want.code.dtype and have.code.shape == want.code.shape
            np.testing.assert_array_equal(have.consts, want.consts)
            np.testing.assert_array_equal(have.node_pc, want.node_pc)
            assert have.value_depth == want.value_depth
    assert B.lower_many([]) == []


def test_batch_lowering_refuses_what_the_reference_refuses():
    pset = sets.get_pset("stack")
    tree = parse("RETURN(ADF1, ADF2, 0.0, 0.0, 0.0)", pset)
    adf1, adf2 = tree.searchSubtree(3).start, tree.searchSubtree(4).start
    tree[adf1], tree[adf2] = pset.mapping["ADF2"], pset.mapping["ADF1"]
    good = parse(EXAMPLE, pset)
    with pytest.raises(ValueError, match="cycle"):
        B.lower_many([good, tree])
    tree = parse("RETURN(RECALL_REGISTER(7), 0.0, 0.0, 0.0, 0.0)", pset)
    with pytest.raises(ValueError, match="register 7"):
        B.lower_many([good, tree], registers=6)
    with pytest.raises(ValueError, match="root"):
        B.lower_many([tree[1:2]])
    tree = parse("RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0)", pset)
    tree[2] = gp.Terminal("MYSTERY", True, tree[2].ret)
    with pytest.raises(ValueError, match="no lowering"):
        B.lower_many([good, tree])
