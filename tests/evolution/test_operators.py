import functools
import random

import pytest
from deap import gp

from soldier_deap.arena import get_arena
from soldier_deap.evolution import operators
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.programs import sets
from soldier_deap.programs.parse import parse_program
from soldier_deap.rules import Rules


def assert_valid(tree, pset, rules):
    """Types fit, the root is RETURN, no ADF call in an ADF body, limits hold."""
    assert tree[0].name == "RETURN"
    assert sum(1 for node in tree if node.name == "RETURN") == 1
    assert len(tree) <= rules.max_nodes and tree.height <= rules.max_height
    stack = [sets.Program]
    for node in tree:
        expected = stack.pop()
        assert node.ret is expected, (node.name, node.ret, expected)
        assert not isinstance(node, sets.ParameterChoice)
        stack.extend(reversed(getattr(node, "args", ())))
    assert not stack
    for span in sets.adf_body_slices(tree)[1:]:
        assert not any(tree[i].name in sets.ADF_NAMES for i in range(span.start, span.stop))
    assert str(parse_program(str(tree), pset)) == str(tree)


@pytest.mark.parametrize("mutation", operators.MUTATIONS)
@pytest.mark.parametrize("set_name", sorted(sets.PRIMITIVE_SETS))
def test_thousands_of_variations_keep_trees_valid(set_name, mutation):
    rules = Rules(max_nodes=120, max_height=9)
    config = GPConfig(set_name=set_name, init_min=2, init_max=5, mutation=mutation)
    toolbox = make_toolbox(config, get_arena("paper"), rules)
    random.seed(17)
    population = toolbox.population(n=40)
    for _ in range(60):
        for tree in population:
            assert_valid(tree, toolbox.pset, rules)
        a, b = random.sample(range(len(population)), 2)
        population[a], population[b] = toolbox.mate(
            toolbox.clone(population[a]), toolbox.clone(population[b])
        )
        for i in random.sample(range(len(population)), 10):
            (population[i],) = toolbox.mutate(toolbox.clone(population[i]))
    for tree in population:
        assert_valid(tree, toolbox.pset, rules)


def test_crossover_that_would_break_the_limit_keeps_the_parents():
    rules = Rules(max_nodes=30)
    pset = sets.make_stack_set(rules)
    toolbox = make_toolbox(GPConfig(), get_arena("paper"), rules)
    big = parse_program(
        "RETURN(ADD(ADD(ADD(1.0, 2.0), ADD(3.0, 4.0)), ADD(ADD(5.0, 6.0), ADD(7.0, 8.0))),"
        " ADD(ADD(1.0, 2.0), ADD(3.0, 4.0)), 0.0, 0.0, 0.0)",
        pset,
    )
    small = parse_program("RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0)", pset)
    random.seed(0)
    for _ in range(200):
        a, b = toolbox.mate(toolbox.individual_from(big), toolbox.individual_from(small))
        assert len(a) <= 30 and len(b) <= 30


def test_mutation_never_replaces_the_root():
    pset = sets.make_plain_set()
    random.seed(4)
    for _ in range(500):
        tree = sets.gen_program(pset, 1, 2)
        (tree,) = operators.mutSubtree(
            tree, lambda pset, type_: gp.genGrow(pset, 0, 2, type_), pset
        )
        assert tree[0].name == "RETURN"


def test_mut_parameter_changes_one_value_in_range():
    pset = sets.make_stack_set()
    line = "RETURN(DO_TWO(1, SHOOT, STORE_IN_REGISTER(5, 2.5)), 0.0, 0.0, 0.0, 0.0)"
    random.seed(1)
    changed = 0
    for _ in range(200):
        tree = parse_program(line, pset)
        (tree,) = operators.mutParameter(tree, pset)
        diff = [(a, b) for a, b in zip(str(tree).split(), line.split(), strict=True) if a != b]
        assert len(diff) <= 1
        changed += bool(diff)
        kinds = [(n.ret, n.arity) for n in tree]
        assert kinds == [(n.ret, n.arity) for n in parse_program(line, pset)]
    assert changed > 100


def test_clone_is_deepcopy_of_a_tree_and_shares_nothing_mutable():
    import copy

    import numpy as np

    from soldier_deap.scores import Tally

    toolbox = make_toolbox(GPConfig(), get_arena("paper"))
    random.seed(5)
    ind = toolbox.individual()
    ind.fitness.values = (1.0, 0.25)
    ind.tally = Tally(n=3, found=1)
    ind.cases = np.array([1, 0, 2], dtype=np.int8)
    fast, slow = operators.clone(ind), copy.deepcopy(ind)
    for twin in (fast, slow):
        assert type(twin) is type(ind) and list(twin) == list(ind)
        assert twin.fitness.values == (1.0, 0.25) and twin.fitness is not ind.fitness
        assert twin.tally == ind.tally and np.array_equal(twin.cases, ind.cases)
        assert twin.cases is not ind.cases
    fast[len(fast) - 1] = sets.constant(toolbox.pset, 7.5)  # a leaf of ADF4's body
    del fast.fitness.values
    assert list(ind) == list(slow) and ind.fitness.values == (1.0, 0.25)
    # read-only case scores (as evaluation leaves them) are shared, a writable array is not
    ind.cases.flags.writeable = False
    shared = operators.clone(ind)
    assert shared.cases is ind.cases
    with pytest.raises(ValueError):
        shared.cases[0] = 3
    genes = [ind, ind]
    assert operators.clone(genes) == genes and operators.clone(genes)[0] is not ind


@pytest.mark.parametrize("set_name", ["stack", "typed"])
def test_limit_draws_and_keeps_exactly_as_deaps_two_static_limits(set_name):
    import operator

    rules = Rules(max_nodes=60, max_height=7)
    toolbox = make_toolbox(GPConfig(set_name=set_name, init_max=5), get_arena("paper"), rules)
    mate = functools.partial(operators.cxSubtree, pset=toolbox.pset)
    deap_mate = gp.staticLimit(key=len, max_value=rules.max_nodes)(mate)
    deap_mate = gp.staticLimit(key=operator.attrgetter("height"), max_value=rules.max_height)(
        deap_mate
    )
    (ours,) = operators.limit(rules)
    ours = ours(mate)
    random.seed(11)
    population = toolbox.population(n=30)
    kept = 0
    for step in range(300):
        a, b = random.sample(range(len(population)), 2)
        state = random.getstate()
        left = deap_mate(toolbox.clone(population[a]), toolbox.clone(population[b]))
        after = random.getstate()
        random.setstate(state)
        right = ours(toolbox.clone(population[a]), toolbox.clone(population[b]))
        assert random.getstate() == after, step
        assert [str(t) for t in left] == [str(t) for t in right], step
        kept += sum(str(t) in (str(population[a]), str(population[b])) for t in right)
        for t in right:
            assert len(t) <= rules.max_nodes and operators.height(t) == t.height <= rules.max_height
        population[a], population[b] = right
    assert kept > 0  # the limits did act


def test_random_position_never_offers_the_root():
    pset = sets.make_stack_set()
    tree = parse_program("RETURN(SHOOT, 0.0, 0.0, 0.0, ADD(1.0, 2.0))", pset)
    rets = [node.ret for node in tree]  # what cxSubtree draws from, type by type
    random.seed(2)
    drawn = {t: {operators._random_position(rets, t) for _ in range(200)} for t in set(rets[1:])}
    assert sets.Program not in drawn
    assert sorted(i for v in drawn.values() for i in v) == list(range(1, len(tree)))


@pytest.mark.parametrize("set_name", sorted(sets.PRIMITIVE_SETS))
def test_crossover_knows_its_childrens_heights(set_name):
    toolbox = make_toolbox(GPConfig(set_name=set_name, init_max=6), get_arena("paper"))
    random.seed(8)
    population = toolbox.population(n=30)
    for step in range(200):
        a, b = random.sample(population, 2)
        a, b = operators.clone(a), operators.clone(b)
        operators._KNOWN_HEIGHTS.clear()
        children = operators.cxSubtree(a, b, toolbox.pset)
        for child in children:
            assert operators._KNOWN_HEIGHTS[id(child)] == (len(child), child.height), step
        population[step % 30] = children[0]
    operators._KNOWN_HEIGHTS.clear()


def textbook_crossover(tree1, tree2, pset):
    # DEAP's cxOnePoint with the types sorted by name, and sets.repair of both trees
    def positions(tree):
        found = {}
        for i, node in enumerate(tree[1:], 1):
            found.setdefault(node.ret, []).append(i)
        return found

    types1, types2 = positions(tree1), positions(tree2)
    common = sorted(set(types1) & set(types2), key=lambda t: t.__name__)
    if common:
        type_ = random.choice(common)
        span1 = tree1.searchSubtree(random.choice(types1[type_]))
        span2 = tree2.searchSubtree(random.choice(types2[type_]))
        tree1[span1], tree2[span2] = tree2[span2], tree1[span1]
    return sets.repair(tree1, pset), sets.repair(tree2, pset)


@pytest.mark.parametrize("set_name", sorted(sets.PRIMITIVE_SETS))
def test_crossover_is_the_textbook_one_with_the_same_draws(set_name):
    toolbox = make_toolbox(GPConfig(set_name=set_name, init_max=6), get_arena("paper"))
    random.seed(21)
    population = toolbox.population(n=40)
    repaired = 0  # crossovers that carried an ADF call into an ADF body
    for step in range(400):
        a, b = random.sample(population, 2)
        state = random.getstate()
        ours = operators.cxSubtree(operators.clone(a), operators.clone(b), toolbox.pset)
        random.setstate(state)
        theirs = textbook_crossover(operators.clone(a), operators.clone(b), toolbox.pset)
        assert [str(t) for t in ours] == [str(t) for t in theirs], step
        adf_calls = sum(n.name in sets.ADF_NAMES for t in (a, b) for n in t)
        repaired += sum(n.name in sets.ADF_NAMES for t in ours for n in t) < adf_calls
        population[step % 40] = ours[step % 2]
    operators._KNOWN_HEIGHTS.clear()
    # the typed sets' random trees hold few ADF calls (a dozen in 40 trees)
    assert repaired > 0 or set_name.startswith("typed")


@pytest.mark.parametrize("set_name", sorted(sets.PRIMITIVE_SETS))
def test_one_pass_repair_equals_sets_repair(set_name):
    pset = sets.get_pset(set_name)
    random.seed(12)
    for k in range(300):
        raw = gp.PrimitiveTree(gp.genHalfAndHalf(pset, 1 + k % 3, 2 + k % 6))
        slow = sets.repair(gp.PrimitiveTree(raw), pset)
        fast = operators.repair(gp.PrimitiveTree(raw), pset)
        assert [type(n) for n in fast] == [type(n) for n in slow]
        assert [getattr(n, "value", n.name) for n in fast] == [
            getattr(n, "value", n.name) for n in slow
        ]
        assert str(fast) == str(slow)
    with pytest.raises(ValueError, match="root"):
        operators.repair(gp.PrimitiveTree(raw[1:2]), pset)


def _children(tree, index):
    """The direct child subtrees of node ``index``, as strings."""
    out, child = [], index + 1
    for _ in range(tree[index].arity):
        span = tree.searchSubtree(child)
        out.append(str(gp.PrimitiveTree(tree[span])))
        child = span.stop
    return out


def _one_node_around(outer, inner):
    """Whether ``outer`` is ``inner`` with one subtree S at some place replaced by a new
    node that has S as a direct child (same nodes before and after that place)."""
    for i in range(1, min(len(inner), len(outer))):
        if [n.name for n in inner[:i]] != [n.name for n in outer[:i]]:
            break
        span, wide = inner.searchSubtree(i), outer.searchSubtree(i)
        after = [n.name for n in inner[span.stop :]] == [n.name for n in outer[wide.stop :]]
        if after and str(gp.PrimitiveTree(inner[span])) in _children(outer, i):
            return True
    return False


@pytest.mark.parametrize("set_name", sorted(sets.PRIMITIVE_SETS))
def test_insert_wraps_a_subtree_in_a_new_node_and_shrink_takes_one_away(set_name):
    pset = sets.get_pset(set_name)
    expr = functools.partial(gp.genGrow, min_=0, max_=2)
    random.seed(5)
    wrapped = shrunk = 0
    for _ in range(200):
        tree = sets.gen_program(pset, 2, 5, rng=random.Random(random.random()))
        before = gp.PrimitiveTree(tree)
        (after,) = operators.mutInsert(gp.PrimitiveTree(tree), expr, pset)
        assert_valid(after, pset, Rules())
        if len(after) > len(before):  # not a parameter's new value
            wrapped += _one_node_around(after, before)
        (small,) = operators.mutShrink(gp.PrimitiveTree(tree), pset)
        assert_valid(small, pset, Rules())
        if len(small) < len(before):
            assert _one_node_around(before, small)
            shrunk += 1
        else:
            assert str(small) == str(before)
    assert wrapped > 100 and shrunk > 100


def test_insert_puts_the_old_subtree_under_the_new_node():
    pset = sets.get_pset("typed")
    tree = parse_program("RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0)", pset)
    random.seed(3)
    seen = set()
    for _ in range(60):
        (after,) = operators.mutInsert(
            gp.PrimitiveTree(tree), functools.partial(gp.genGrow, min_=0, max_=1), pset
        )
        main = gp.PrimitiveTree(after[after.searchSubtree(1)])
        if main[0].name != "SHOOT":
            assert "SHOOT" in [node.name for node in main[1:]]
            seen.add(main[0].name)
    assert "IF" in seen  # SHOOT wrapped in a condition


def test_random_position_makes_deaps_draw_of_a_node_of_the_type():
    # DEAP's cxOnePoint: random.choice of the list of positions of the type (root left out)
    kinds = [sets.Number, sets.Program, sets.Bool, float]
    rng = random.Random(4)
    for trial in range(300):
        rets = [rng.choice(kinds) for _ in range(rng.randint(2, 40))]
        for type_ in set(rets[1:]):
            random.seed(trial)
            expected = random.choice([i for i in range(1, len(rets)) if rets[i] is type_])
            after = random.random()
            random.seed(trial)
            assert operators._random_position(rets, type_) == expected
            assert random.random() == after, "a different number of draws"
