import random

import pytest
from deap import gp

from soldier_deap.programs import sets
from soldier_deap.rules import Rules

SET_NAMES = sorted(sets.PRIMITIVE_SETS)

TABLE_1 = {
    "RETURN", "ADD", "SUBTRACT", "IFGTZ", "IF_I_AM_HURT", "IF_I_CAN_SEE_IT",
    "IF_I_HAVE_SEEN_IT", "IF_I_HAVE_HURT_IT", "IF_WE_SEE_EACH_OTHER", "STORE_IN_REGISTER",
    "MY_X_POS", "MY_Y_POS", "MY_DIRECTION", "DISTANCE_IN_DIRECTION", "TURN_LEFT", "TURN_RIGHT",
    "TURN_AROUND", "MOVE_FORWARD", "MOVE_BACKWARD", "MOVE_LEFT", "MOVE_RIGHT", "UNDO_MOVE",
    "SHOOT", "RECALL_REGISTER", "ADF1", "ADF2", "ADF3", "ADF4",
}  # fmt: skip
TABLE_2 = {
    "DO_TWO", "DO_THREE", "IFXGT", "IFYGT", "IF_IWG_CLOSE", "IF_IHB_CLOSE", "PUSH_MY_POSITION",
    "PUSH_TARGET_POSITION", "DISTANCE_TO_IHB", "DISTANCE_TO_IWG", "PUSH_SAFE_POSITION",
    "TURN_TO_IHB", "TURN_TO_IWG", "MOVE_TO_IHB", "MOVE_TO_IWG", "POP_IHB", "POP_IWG",
}  # fmt: skip


def node_names(pset):
    names = {p.name for prims in pset.primitives.values() for p in prims}
    names |= {t.name for terms in pset.terminals.values() for t in terms if t.arity == 0}
    return {n for n in names if not n.isdigit() and n != sets.CONSTANT}


def test_plain_and_stack_sets_hold_exactly_the_papers_tables():
    # VALUE of Table 1 is the float constant, written as a bare float literal.
    assert node_names(sets.make_plain_set()) == TABLE_1
    assert node_names(sets.make_stack_set()) == TABLE_1 | TABLE_2


@pytest.mark.parametrize("name", SET_NAMES)
def test_every_set_is_a_deap_typed_set_with_a_return_root(name):
    pset = sets.make_pset(name)
    assert isinstance(pset, gp.PrimitiveSetTyped)
    assert pset.ret is sets.Program
    assert [p.name for p in pset.primitives[sets.Program]] == ["RETURN"]
    assert pset.primitives[sets.Program][0].args[1:] == [float] * 4


@pytest.mark.parametrize("name", SET_NAMES)
def test_every_type_has_a_terminal_and_a_primitive(name):
    pset = sets.make_pset(name)
    for type_ in pset.terminals:
        if type_ is sets.Program:
            continue
        assert pset.terminals[type_], type_
        assert pset.primitives[type_], type_


@pytest.mark.parametrize("name", SET_NAMES)
@pytest.mark.parametrize("kind", ["full", "grow", "half_and_half"])
def test_deap_generators_never_fail_and_trees_are_valid_programs(name, kind):
    pset = sets.make_pset(name)
    rng = random.Random(7)
    for i in range(300):
        low = 1 + i % 4
        tree = sets.gen_program(pset, low, low + i % 5, rng=rng, kind=kind)
        assert tree[0].name == "RETURN"
        assert tree.height <= low + i % 5
        for span in sets.adf_body_slices(tree)[1:]:
            assert not any(tree[j].name in sets.ADF_NAMES for j in range(span.start, span.stop))
        assert not any(isinstance(node, sets.ParameterChoice) for node in tree)
        gp.compile(tree, pset)


@pytest.mark.parametrize("name", SET_NAMES)
def test_subtrees_of_every_type_grow_from_height_zero(name):
    # DEAP's mutUniform grows subtrees with its own expr function, from height 0.
    pset = sets.make_pset(name)
    random.seed(3)
    for type_ in pset.terminals:
        if type_ is sets.Program:
            continue
        for _ in range(100):
            for generator in (gp.genFull, gp.genGrow, gp.genHalfAndHalf):
                expr = generator(pset, 0, 3, type_=type_)
                assert expr[0].ret is type_


@pytest.mark.parametrize("name", SET_NAMES)
def test_parameters_stay_in_their_ranges(name):
    rules = Rules(registers=6)
    pset = sets.make_pset(name, rules)
    rng = random.Random(11)
    seen = {}
    for _ in range(200):
        tree = sets.gen_program(pset, 2, 6, rng=rng)
        for node in tree:
            if node.ret in sets.PARAMETER_TYPES:
                assert node.value in sets.parameter_values(node.ret, rules)
                seen.setdefault(node.ret, set()).add(node.value)
            elif node.name == sets.CONSTANT:
                assert 0.0 <= node.value <= 20.0
    assert seen[sets.StoreRegister] <= {3, 4, 5}
    assert seen[sets.Register] <= set(range(6))


def test_repair_replaces_adf_calls_inside_adf_bodies_only():
    pset = sets.make_stack_set()
    from soldier_deap.programs.parse import parse_program

    tree = parse_program("RETURN(ADD(ADF1, ADF2), 0.0, 0.0, 0.0, 0.0)", pset)
    adf1 = pset.mapping["ADF1"]
    # put ADF calls into the bodies of ADF1 and ADF3 by hand, then repair
    tree[5] = adf1
    tree[7] = pset.mapping["ADF4"]
    sets.repair(tree, pset)
    assert str(tree) == "RETURN(ADD(ADF1, ADF2), 0.0, 0.0, 0.0, 0.0)"


def test_repair_rejects_a_tree_without_return_root():
    pset = sets.make_plain_set()
    with pytest.raises(ValueError, match="RETURN"):
        sets.repair(gp.PrimitiveTree([pset.mapping["SHOOT"]]), pset)


def test_gen_program_is_driven_by_the_given_random_state_only():
    pset = sets.make_stack_set()
    a = [str(sets.gen_program(pset, 2, 5, rng=random.Random(5))) for _ in range(3)]
    random.seed(123)
    b = [str(sets.gen_program(pset, 2, 5, rng=random.Random(5))) for _ in range(3)]
    assert a == b
    rng = random.Random(5)
    first, second = sets.gen_program(pset, 2, 5, rng=rng), sets.gen_program(pset, 2, 5, rng=rng)
    assert str(first) == a[0] and str(second) != str(first)


def test_gen_program_refuses_a_program_of_height_zero():
    with pytest.raises(ValueError, match="min_"):
        sets.gen_program(sets.make_plain_set(), 0, 3)


def test_check_limits_counts_nodes_and_height_as_deap_does():
    pset = sets.make_plain_set()
    rng = random.Random(2)
    tree = sets.gen_program(pset, 5, 5, rng=rng, kind="full")
    sets.check_limits(tree, Rules(max_nodes=len(tree), max_height=tree.height))
    with pytest.raises(ValueError, match="nodes"):
        sets.check_limits(tree, Rules(max_nodes=len(tree) - 1))
    with pytest.raises(ValueError, match="height"):
        sets.check_limits(tree, Rules(max_height=tree.height - 1))


def test_unknown_set_name_lists_the_known_ones():
    with pytest.raises(
        ValueError, match="plain, stack, stack-sneak, stack-stalk, stack-stealth, typed"
    ):
        sets.make_pset("stacks")


def test_do_nodes_are_made_in_random_mode_a_third_of_the_time():
    pset = sets.make_stack_set()
    rng = random.Random(8)
    modes = []
    for _ in range(600):
        tree = sets.gen_program(pset, 2, 6, rng=rng)
        modes += [tree[i + 1].value for i, node in enumerate(tree) if node.name.startswith("DO_")]
    share = sum(modes) / len(modes)
    assert len(modes) > 1000
    assert abs(share - 1 / 3) < 0.04, share
