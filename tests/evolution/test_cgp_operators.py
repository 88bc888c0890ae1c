import copy
import random

import pytest

from soldier_deap import contexts
from soldier_deap.arena import get_arena
from soldier_deap.evolution import cgp_operators as cgp
from soldier_deap.evolution import operators
from soldier_deap.evolution.toolbox import GPConfig, make_toolbox
from soldier_deap.genes import ContextSpec, Gene
from soldier_deap.programs import sets
from soldier_deap.programs.parse import parse_program
from soldier_deap.rules import DEFAULT_RULES, Rules

PSET = sets.get_pset("stack")
XY = ContextSpec("nearest", "xy")
GENERIC = ContextSpec("nearest", "generic")
STAGES = ContextSpec("stages")
ACTIONS = ("SHOOT", "MOVE_FORWARD", "TURN_LEFT", "MOVE_LEFT", "TURN_RIGHT", "MOVE_RIGHT")
BIG = (
    "RETURN(ADD(ADD(ADD(1.0, 2.0), ADD(3.0, 4.0)), ADD(ADD(5.0, 6.0), ADD(7.0, 8.0))),"
    " ADD(ADD(1.0, 2.0), ADD(3.0, 4.0)), 0.0, 0.0, 0.0)"
)


class Individual(list):
    """A list that can take the ``last_variation`` attribute, as creator classes can."""


def tree(main="SHOOT"):
    return parse_program(f"RETURN({main}, 0.0, 0.0, 0.0, 0.0)", PSET)


def individual(points, mains=ACTIONS):
    return Individual(Gene(p, tree(m)) for p, m in zip(points, mains, strict=False))


def generic_point(**values):
    point = dict.fromkeys(contexts.GENERIC_DIMENSIONS, 0.0)
    point.update(x=10.0, y=10.0, facing=1.0)
    point.update(values)
    return [point[name] for name in contexts.GENERIC_DIMENSIONS]


def crossed(ind1, ind2, spec, seeds=range(60), **kwargs):
    """Yield (recipient, donor, recipient before, donor before, record) per seed, on copies."""
    for seed in seeds:
        a, b = copy.deepcopy(ind1), copy.deepcopy(ind2)
        random.seed(seed)
        assert cgp.cxContextual(a, b, PSET, spec, **kwargs) == (a, b)
        if hasattr(a, "last_variation"):
            yield a, b, ind1, ind2, a.last_variation
        else:
            yield b, a, ind2, ind1, b.last_variation


def test_nearest_donor_is_nearest_by_scaled_l1_not_raw_l1():
    # Raw L1 would pick gene 0 (one boolean apart: 1) over gene 1 (x 9 apart: 9) and
    # gene 2 (facing 7 apart: 7); scaled, they are 1.0, 9/18 and 7/7 away.
    recipient = individual([generic_point(sees=0.0)])
    donor = individual([generic_point(sees=1.0), generic_point(x=19.0), generic_point(facing=8.0)])
    assert cgp.nearest_gene(recipient[0].point, donor, GENERIC) == 1
    seen = 0
    for _, _, rec_before, _, record in crossed(recipient, donor, GENERIC, nearest_share=1.0):
        assert record["nearest"] is True
        if rec_before is recipient:
            assert record["donor_gene"] == 1
            seen += 1
    assert seen > 10


def test_nearest_donor_ties_go_to_the_first_listed():
    donor = individual([[2.0, 2.0], [10.0, 7.0], [10.0, 13.0], [10.0, 10.0]])
    # (10, 10) is 3 away from genes 1 and 2; gene 3 is not there when we ask.
    assert cgp.nearest_gene([10.0, 10.0], donor[:3], XY) == 1
    assert cgp.nearest_gene([10.0, 10.0], donor, XY) == 3
    assert cgp.nearest_gene([6.0, 4.5], donor, XY) == 0  # 6.5 from gene 0 and from gene 1


def test_every_donor_choice_matches_a_brute_force_nearest():
    ind1 = individual([[3.0, 3.0], [15.0, 4.0], [9.0, 17.0]])
    ind2 = individual([[4.0, 2.0], [9.0, 9.0], [16.0, 16.0], [9.0, 9.0]])
    scale = contexts.space_scales("xy", DEFAULT_RULES)
    for _, donor, rec_before, _, record in crossed(ind1, ind2, XY, nearest_share=1.0):
        point = rec_before[record["recipient_gene"]].point
        distances = [
            sum(abs(p - q) * s for p, q, s in zip(point, g.point, scale, strict=True))
            for g in donor
        ]
        assert record["donor_gene"] == distances.index(min(distances))


def test_nearest_share_zero_picks_any_donor_gene():
    ind1 = individual([[3.0, 3.0]])
    ind2 = individual([[3.0, 3.0], [18.0, 18.0], [1.0, 18.0]])
    chosen = set()
    for _, _, rec_before, _, record in crossed(ind1, ind2, XY, range(80), nearest_share=0.0):
        assert record["nearest"] is False
        if rec_before is ind1:
            chosen.add(record["donor_gene"])
    assert chosen == {0, 1, 2}


def test_crossover_changes_only_the_recipient_gene_and_never_the_donor():
    ind1 = individual([[3.0, 3.0], [15.0, 4.0]])
    ind2 = individual([[4.0, 2.0], [9.0, 9.0], [16.0, 16.0]], mains=("DO_TWO(0, SHOOT, UNDO_MOVE)",
                      "IF_I_CAN_SEE_IT(SHOOT, TURN_LEFT)", "ADD(MY_X_POS, 3.0)"))  # fmt: skip
    changed = 0
    for rec, donor, rec_before, donor_before, record in crossed(ind1, ind2, XY, nearest_share=0.5):
        assert donor == donor_before and not hasattr(donor, "last_variation")
        for i, (gene, old) in enumerate(zip(rec, rec_before, strict=True)):
            if i != record["recipient_gene"]:
                assert gene == old
            else:
                changed += gene.tree != old.tree
    assert changed > 0


def test_recipient_point_moves_to_the_midpoint_rounded_in_discrete_dimensions():
    ind1 = individual([[3.0, 4.0]])
    ind2 = individual([[6.0, 9.0]])
    for rec, _, _, _, _ in crossed(ind1, ind2, XY, range(10), evolve_contexts=True):
        assert rec[0].point == [5.0, 7.0]  # 4.5 and 6.5 round half up


def test_midpoint_flips_a_coin_only_in_booleans_that_differ():
    a = generic_point(x=2.0, sees=1.0, hurt=1.0, enemy_distance=3.0, wall_0=4.0)
    b = generic_point(x=5.0, sees=1.0, hurt=0.0, enemy_distance=4.0, wall_0=7.0)
    names = contexts.GENERIC_DIMENSIONS
    hurt = set()
    for rec, _, _, _, _ in crossed(individual([a]), individual([b]), GENERIC, evolve_contexts=True):
        point = dict(zip(names, rec[0].point, strict=True))
        assert point["x"] == 4.0 and point["wall_0"] == 6.0  # 3.5 -> 4, 5.5 -> 6
        assert point["enemy_distance"] == 3.5  # continuous: the mean
        assert point["sees"] == 1.0 and point["has_seen"] == 0.0  # shared booleans stay
        hurt.add(point["hurt"])
    assert hurt == {0.0, 1.0}


@pytest.mark.parametrize("spec", [XY, STAGES])
def test_fixed_contexts_never_move(spec):
    points = [[3.0, 3.0], [15.0, 4.0], [9.0, 17.0], [1.0, 1.0], [19.0, 19.0]]
    if not spec.has_points:
        points = [None] * 5
    ind1, ind2 = individual(points), individual(points[::-1])
    for rec, _, before, _, record in crossed(ind1, ind2, spec, nearest_share=1.0):
        assert [g.point for g in rec] == [g.point for g in before]
        if not spec.has_points:
            assert record["donor_gene"] == record["recipient_gene"]  # same stage
    ind = individual(points)
    for seed in range(20):
        random.seed(seed)
        cgp.mutGenes(ind, lambda t: (tree("MOVE_BACKWARD"),), spec, context_chance=1.0)
        assert [g.point for g in ind] == points and ind.last_variation["moved"] == []


def test_crossover_keeps_the_size_limit_or_the_old_tree():
    rules = Rules(max_nodes=30)
    ind1, ind2 = individual([[3.0, 3.0]], mains=("ADD(1.0, 2.0)",)), individual([[4.0, 4.0]])
    ind1[0].tree = parse_program(BIG, PSET)
    ind2[0].tree = parse_program(BIG, PSET)
    limited = 0
    for rec, _, before, _, record in crossed(ind1, ind2, XY, rules=rules):
        assert len(rec[0].tree) <= 30
        if record["limited"]:
            assert rec[0].tree == before[0].tree
            limited += 1
    assert 0 < limited < 60


def recording_mutation():
    touched = []

    def mutate(t):
        touched.append(str(t))
        return (tree("UNDO_MOVE"),)

    return mutate, touched


def test_several_gene_mutation_touches_only_the_genes_it_names():
    counts = set()
    for seed in range(40):
        ind = individual([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0], [13.0, 13.0]])
        before = copy.deepcopy(ind)
        mutate, touched = recording_mutation()
        random.seed(seed)
        (out,) = cgp.mutGenes(ind, mutate, XY, several=1.0)
        assert out is ind
        chosen = ind.last_variation["genes"]
        assert ind.last_variation["op"] == "mut" and len(chosen) >= 2
        assert touched == [str(before[i].tree) for i in chosen]
        for i, (gene, old) in enumerate(zip(ind, before, strict=True)):
            assert (gene == old) is (i not in chosen)
        counts.add(len(chosen))
    assert counts == {2, 3, 4}


def test_single_gene_mutation_and_an_individual_of_one_gene():
    for seed in range(10):
        ind = individual([[1.0, 1.0], [5.0, 5.0], [9.0, 9.0]])
        random.seed(seed)
        cgp.mutGenes(ind, recording_mutation()[0], XY, several=0.0)
        assert len(ind.last_variation["genes"]) == 1
    ind = individual([[1.0, 1.0]])
    cgp.mutGenes(ind, recording_mutation()[0], XY, several=1.0)
    assert ind.last_variation["genes"] == [0] and str(ind[0].tree).startswith("RETURN(UNDO")


def test_mutation_nudges_points_only_when_contexts_evolve():
    moved_any = False
    for seed in range(20):
        ind = individual([[5.0, 5.0], [9.0, 9.0], [13.0, 13.0]])
        before = copy.deepcopy(ind)
        random.seed(seed)
        cgp.mutGenes(ind, recording_mutation()[0], XY, True, several=1.0, context_chance=0.5)
        record = ind.last_variation
        assert set(record["moved"]) <= set(record["genes"])
        for i, (gene, old) in enumerate(zip(ind, before, strict=True)):
            if i not in record["moved"]:
                assert gene.point == old.point
            else:
                assert all(1.0 <= v <= 19.0 and v == int(v) for v in gene.point)
        moved_any |= bool(record["moved"])
    assert moved_any


def test_toolbox_mutation_keeps_the_size_limits():
    rules = Rules(max_nodes=40, max_height=6)
    toolbox = make_toolbox(GPConfig(), get_arena("paper"), rules)
    random.seed(3)
    ind = Individual(cgp.genesFromRandom(3, toolbox.pset, XY, 2, 4, rules=rules))
    for _ in range(50):
        cgp.mutGenes(ind, toolbox.mutate, XY, True, several=0.5, context_chance=0.3, rules=rules)
        assert all(operators.within_limits(g.tree, rules) for g in ind)


def test_random_genes_of_each_kind():
    random.seed(1)
    nearest = cgp.genesFromRandom(3, PSET, GENERIC)
    low, high = contexts.space_bounds("generic", DEFAULT_RULES)
    assert len(nearest) == 3
    for gene in nearest:
        assert all(lo <= v <= hi for v, lo, hi in zip(gene.point, low, high, strict=True))
        assert gene.tree[0].name == "RETURN" and operators.within_limits(gene.tree)
    assert [g.point for g in cgp.genesFromRandom(None, PSET, STAGES)] == [None] * 5
    assert len(cgp.genesFromRandom(None, PSET, ContextSpec("rooms"), arena=get_arena("paper"))) == 4
    with pytest.raises(ValueError, match="5 genes"):
        cgp.genesFromRandom(3, PSET, STAGES)
