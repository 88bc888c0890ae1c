import copy
import functools
import random
import time

import pytest
from deap import base, gp

from soldier_deap import scores
from soldier_deap.arena import get_arena
from soldier_deap.engine.play import play_many
from soldier_deap.evolution import operators
from soldier_deap.evolution.specialize import specialize
from soldier_deap.genes import ContextSpec, Gene
from soldier_deap.programs import sets
from soldier_deap.programs.parse import parse_program
from soldier_deap.rules import DEFAULT_RULES

PSET = sets.get_pset("stack")
XY = ContextSpec("nearest", "xy")
MUTATE = functools.partial(
    operators.mutSubtree, expr=functools.partial(gp.genGrow, min_=0, max_=2), pset=PSET
)
SOLDIER = (
    "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT, MOVE_FORWARD))),"
    " 0.0, 0.0, 0.0, 0.0)"
)
TINY = dict(subpopulations=2, size=3, fixed_generations=2, patience=3, max_generations=40)


class Fitness(base.Fitness):
    weights = (1.0,)


class Individual(list):
    """A contextual individual with a DEAP fitness, as a creator class would make it."""

    def __init__(self, genes=()):
        super().__init__(genes)
        self.fitness = Fitness()


def walker():
    tree = parse_program("RETURN(MOVE_FORWARD, 0.0, 0.0, 0.0, 0.0)", PSET)
    ind = Individual([Gene([10.0, 10.0], tree)])
    ind.fitness.values = (0.0,)
    return ind


class Recorder:
    """An ``evaluate`` that keeps every batch it is given."""

    def __init__(self, fitness):
        self.fitness = fitness
        self.batches = []

    def __call__(self, batch):
        self.batches.append([copy.deepcopy(genes) for genes in batch])
        return [self.fitness(genes) for genes in batch]


def shoots(genes):
    return (float(sum(node.name == "SHOOT" for node in genes[-1].tree)),)


def test_no_progress_returns_the_same_individual_after_patience_generations():
    random.seed(4)
    ind = walker()
    before = copy.deepcopy(list(ind))
    evaluate = Recorder(lambda genes: (0.0,))
    result, report = specialize(ind, evaluate, PSET, XY, toolbox_mutate=MUTATE, **TINY)
    assert result is ind and list(ind) == before and ind.fitness.valid
    assert report["succeeded"] is False and report["best_fitness"] is None
    assert report["generations"] == 3 and report["stopped"] == "patience"
    # One call for the baseline and the initial candidates, then one a generation.
    assert report["evaluations"] == len(evaluate.batches) == report["generations"] + 1
    assert [len(b) for b in evaluate.batches] == [1 + 2 * 3, 2 * 2, 2 * 2, 2 * 2]
    assert evaluate.batches[0][0] == before  # the baseline: the individual alone


def test_a_reachable_reward_adds_the_best_gene():
    random.seed(5)
    ind = walker()
    before = copy.deepcopy(list(ind))
    evaluate = Recorder(shoots)
    options = dict(TINY, patience=8)
    result, report = specialize(ind, evaluate, PSET, XY, toolbox_mutate=MUTATE, **options)
    assert report["succeeded"] and report["baseline"] == (0.0,)
    assert result is not ind and type(result) is Individual
    assert list(ind) == before and ind.fitness.valid  # the original is untouched
    assert len(result) == 2 and result[0] is ind[0] and not result.fitness.valid
    assert shoots(result) == report["best_fitness"] > (0.0,)
    assert result[1].point == report["point"]
    # The best over every batch, found at best_generation (progress = strictly better).
    best = max(shoots(genes) for batch in evaluate.batches for genes in batch[1:])
    assert report["best_fitness"] == best
    # Evolution, not luck of the draw: better than every initial candidate.
    assert best > max(shoots(genes) for genes in evaluate.batches[0][1:])
    assert report["best_generation"] > 0
    assert report["evaluations"] == len(evaluate.batches) == report["generations"] + 1
    assert report["generations"] <= options["max_generations"]
    if report["stopped"] == "patience":
        assert report["generations"] == report["best_generation"] + options["patience"]


def test_contexts_are_shared_and_fixed_in_phase_one_and_move_after():
    random.seed(6)
    evaluate = Recorder(lambda genes: (float(len(genes[-1].tree)),))  # big trees win forever
    options = dict(TINY, fixed_generations=4, patience=50, max_generations=12)
    _, report = specialize(
        walker(), evaluate, PSET, XY, toolbox_mutate=MUTATE, mutpb=0.5, context_chance=1.0,
        **options,
    )  # fmt: skip
    assert report["generations"] == 12
    first = [genes[-1].point for genes in evaluate.batches[0][1:]]
    assert first[:3] == [first[0]] * 3 and first[3:] == [first[3]] * 3  # one point a sub-pop
    for batch in evaluate.batches[1:5]:  # generations 1..4: the points do not move
        assert {tuple(genes[-1].point) for genes in batch} <= {tuple(first[0]), tuple(first[3])}
    later = {tuple(genes[-1].point) for batch in evaluate.batches[5:] for genes in batch}
    assert len(later) > 2


def test_only_point_contexts_can_specialize():
    with pytest.raises(ValueError, match="stages"):
        specialize(walker(), Recorder(shoots), PSET, ContextSpec("stages"), toolbox_mutate=MUTATE)


def test_a_real_specialization_with_the_fast_engine():
    arena, rules = get_arena("paper"), DEFAULT_RULES
    ind = Individual([Gene([10.0, 10.0], parse_program(SOLDIER, PSET))])

    def evaluate(batch):
        outcomes = play_many(
            [[g.tree for g in genes] for genes in batch], arena, rules, seed=11, battles=10,
            pset=PSET, selectors=[XY.selector(genes, arena, rules) for genes in batch],
        )  # fmt: skip
        return [scores.points_values(scores.Tally.from_outcomes(o, rules)) for o in outcomes]

    random.seed(7)
    started = time.monotonic()
    result, report = specialize(
        ind, evaluate, PSET, XY, toolbox_mutate=MUTATE, subpopulations=2, size=4,
        fixed_generations=1, patience=2, max_generations=3,
    )  # fmt: skip
    assert time.monotonic() - started < 5.0
    assert report["baseline"] == evaluate([list(ind)])[0]
    assert report["evaluations"] == report["generations"] + 1 <= 4
    if report["succeeded"]:
        assert len(result) == 2 and evaluate([list(result)])[0] == report["best_fitness"]
    else:
        assert result is ind


def test_candidates_can_start_as_mutants_of_the_gene_that_holds_their_point():
    left = parse_program("RETURN(MOVE_LEFT, 0.0, 0.0, 0.0, 0.0)", PSET)
    right = parse_program("RETURN(MOVE_RIGHT, 0.0, 0.0, 0.0, 0.0)", PSET)
    ind = Individual([Gene([1.0, 10.0], left), Gene([19.0, 10.0], right)])
    ind.fitness.values = (0.0,)
    marked = []

    def mark(tree):  # a "mutation" that keeps the tree and says whose it was
        marked.append(str(tree))
        return (tree,)

    random.seed(8)
    evaluate = Recorder(lambda genes: (0.0,))
    specialize(ind, evaluate, PSET, XY, toolbox_mutate=mark, start="mutants", **TINY)
    initial = evaluate.batches[0][1:]
    assert len(initial) == TINY["subpopulations"] * TINY["size"]
    for genes in initial:
        new = genes[-1]
        holder = str(left) if new.point[0] - 1.0 <= 19.0 - new.point[0] else str(right)
        assert str(new.tree) == holder  # the candidate starts from its point's holder
    assert marked[: len(initial)] == [str(g[-1].tree) for g in initial]
    random.seed(8)
    evaluate = Recorder(lambda genes: (0.0,))
    specialize(ind, evaluate, PSET, XY, toolbox_mutate=mark, start="random", **TINY)
    assert any(str(g[-1].tree) not in (str(left), str(right)) for g in evaluate.batches[0][1:])
    with pytest.raises(ValueError, match="unknown specialization start 'copy'"):
        specialize(ind, evaluate, PSET, XY, toolbox_mutate=mark, start="copy", **TINY)
