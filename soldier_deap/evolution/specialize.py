"""Specialization: an individual grows a new gene through an evolutionary competition.

The paper's procedure, for automatic (``nearest``) contexts. Candidate genes
live in sub-populations, each sharing one random context point; a candidate's
fitness is the fitness of the individual with the candidate appended. For the
first ``fixed_generations`` the contexts stay where they were drawn (so the
behaviours become fit for a context before the context can drift "into a
corner" where it is seldom used); after that points may move. The search gives
up after ``patience`` generations without progress, and the individual then
survives unchanged.

Where the paper is silent (chosen here, see ``specialize``'s arguments):

- 4 sub-populations of 10 candidates; breeding always stays within a
  sub-population, in both phases.
- Each generation, per sub-population: the best candidate is kept (elitism of
  one, ties to the first listed); the others are bred as the GP loop breeds
  (:func:`soldier_deap.evolution.algorithms.vary`): tournaments of 2, then
  with ``cxpb`` subtree crossover giving two children, with ``mutpb`` a
  mutation, else a copy.
- Phase 2 (after ``fixed_generations``): a crossover child's point is the
  midpoint of its parents' points, a mutated child's point is nudged with
  probability ``context_chance``.
- Progress: a fitness above the baseline and above the best so far (strictly,
  as tuples). The initial sub-populations are generation 0.

``evaluate`` is the caller's, so this module knows nothing of battles. It
should play the same battles on every call (common random numbers): fitnesses
of different calls are compared, and a kept elite is not evaluated again.
Calls are batched: the first holds the baseline and every initial candidate,
then one call per generation holds every new candidate of every
sub-population, so ``evaluate`` calls = generations + 1.
"""

import copy
import random

from deap import base

from soldier_deap import genes
from soldier_deap.evolution import operators
from soldier_deap.evolution.algorithms import vary
from soldier_deap.evolution.cgp_operators import random_tree
from soldier_deap.programs.sets import within_limits
from soldier_deap.rules import DEFAULT_RULES


class Candidate:
    """A candidate gene, its fitness tuple (``None`` until evaluated) and its parent."""

    __slots__ = ("gene", "fitness", "parent")

    def __init__(self, gene, fitness=None, parent=None):
        self.gene = gene
        self.fitness = fitness
        self.parent = parent

    def child(self):
        """A copy to breed (its own tree and point), with this candidate as its parent."""
        tree, point = copy.deepcopy(self.gene.tree), self.gene.point
        # a manual context is a label (a room letter, a stage name), not a point
        point = point if point is None or isinstance(point, str) else list(point)
        return Candidate(genes.Gene(point, tree), parent=self)


def forget(candidate):
    """Make a bred :class:`Candidate` new: no fitness yet, and no parent held."""
    candidate.fitness = None
    candidate.parent = None


def _tournament(subpopulation):
    # DEAP's selTournament of size 2: draws with replacement, ties to the first drawn.
    a, b = random.choice(subpopulation), random.choice(subpopulation)
    return b if b.fitness > a.fitness else a


def breeding_toolbox(pset, spec, toolbox_mutate, moving, options, rules):
    """The toolbox :func:`~.algorithms.vary` breeds :class:`Candidate` genes with.

    ``toolbox_mutate`` mutates a tree; with ``moving`` the children's context
    points move too (``options``' ``context_chance`` and ``step``: see
    :func:`specialize`), else ``spec`` and ``options`` are not used.
    Specialization and the refinement of :func:`~.cgp.refine_gene` breed with it.
    """
    context_chance, step = options[2:] if moving else (0.0, 0.0)

    def mate(a, b):
        p1, p2 = a.parent, b.parent
        ta, tb = operators.cxSubtree(a.gene.tree, b.gene.tree, pset)
        # The size limit keeps the parent's tree, as ``gp.staticLimit`` does.
        a.gene.tree = ta if within_limits(ta, rules) else copy.deepcopy(p1.gene.tree)
        b.gene.tree = tb if within_limits(tb, rules) else copy.deepcopy(p2.gene.tree)
        if moving:
            a.gene.point = genes.midpoint(p1.gene.point, p2.gene.point, spec, random)
            b.gene.point = genes.midpoint(p2.gene.point, p1.gene.point, spec, random)
        return a, b

    def mutate(child):
        (child.gene.tree,) = toolbox_mutate(child.gene.tree)
        if moving and random.random() < context_chance:
            child.gene.point = genes.nudge(child.gene.point, spec, random, step, rules=rules)
        return (child,)

    toolbox = base.Toolbox()
    toolbox.register("select", lambda sub, k: [_tournament(sub) for _ in range(k)])
    toolbox.register("clone", Candidate.child)
    toolbox.register("mate", mate)
    toolbox.register("mutate", mutate)
    return toolbox


def _new_individual(individual, gene):
    # A shallow copy of the list type (the genes are shared, as DEAP's varAnd
    # clones before it varies), with a fitness of its own, invalid.
    new = type(individual)(list(individual))
    new.append(gene)
    fitness = getattr(new, "fitness", None)
    if fitness is not None:
        if fitness is getattr(individual, "fitness", None):
            new.fitness = copy.deepcopy(fitness)
        del new.fitness.values
    return new


SPECIALIZE_STARTS = ("random", "mutants")
"""How :func:`specialize`'s candidates start (its ``start`` argument)."""


def _holder(gene_list, point, spec, rules):
    # The gene that a soldier measured at ``point`` runs today (the nearest point).
    from soldier_deap import contexts

    scales = contexts.space_scales(spec.space, rules)
    return gene_list[contexts.nearest([g.point for g in gene_list], scales, point)]


def specialize(
    individual,
    evaluate,
    pset,
    spec,
    *,
    toolbox_mutate,
    subpopulations=4,
    size=10,
    fixed_generations=100,
    patience=200,
    max_generations=300,
    cxpb=0.8,
    mutpb=0.15,
    context_chance=0.1,
    step=0.1,
    init_min=2,
    init_max=6,
    rules=DEFAULT_RULES,
    start="random",
):
    """Try to grow a new gene for ``individual`` by a competition of candidate genes.

    Args:
        individual: A contextual individual (list of genes) with ``nearest``
            contexts; not changed.
        evaluate: ``evaluate(list_of_gene_lists) -> list of fitness tuples``,
            larger better (compared as tuples); see the module docstring.
        pset: The primitive set of the trees.
        spec: The :class:`~soldier_deap.genes.ContextSpec` (must have points).
        toolbox_mutate: ``mutate(tree) -> (tree,)`` keeping the size limits,
            e.g. the GP toolbox's ``mutate``.
        subpopulations: Number of sub-populations, each with one shared point.
        size: Candidates per sub-population (>= 2).
        fixed_generations: Generations during which points stay fixed.
        patience: Generations without progress after which the search stops.
        max_generations: Most generations.
        cxpb: Probability that a new candidate comes from crossover.
        mutpb: Probability that it comes from mutation (else a copy).
        context_chance: Phase 2: probability that a mutated candidate's point moves.
        step: Length of such a move, in scaled units.
        init_min: Least height of the initial random trees.
        init_max: Greatest height of the initial random trees.
        rules: The :class:`~soldier_deap.rules.Rules` (limits, space bounds).
        start: How candidates start: ``"random"`` (the paper: random trees) or
            ``"mutants"`` (each a mutant, by ``toolbox_mutate``, of the tree of
            the gene that holds its sub-population's point today, so a new
            gene starts as a variation of what the soldier already does there).

    Returns:
        ``(result, report)``. ``result`` is ``individual`` itself when no
        candidate ever beat the baseline, else a new individual of its type
        with the best candidate appended and an invalid fitness. ``report`` is
        a dict: ``generations`` run, ``evaluations`` (calls of ``evaluate``),
        ``candidates`` evaluated, ``baseline``, ``best_fitness`` (``None`` if
        none beat the baseline), ``best_generation``, ``succeeded``,
        ``stopped`` (``"patience"`` or ``"max_generations"``) and ``point``.
        Draws from the global ``random``.
    """
    if not spec.has_points:
        raise ValueError(
            f"specialization grows a gene with a point; {spec.kind} contexts are fixed"
        )
    if subpopulations < 1 or size < 2 or patience < 1 or max_generations < 0:
        raise ValueError(
            "specialize needs subpopulations >= 1, size >= 2, patience >= 1, max_generations >= 0"
        )
    if start not in SPECIALIZE_STARTS:
        raise ValueError(f"unknown specialization start {start!r}; known: {SPECIALIZE_STARTS}")
    base = list(individual)
    population = []
    for _ in range(subpopulations):
        point = genes.random_point(spec, random, rules)
        if start == "mutants":
            holder = _holder(base, point, spec, rules).tree
            trees = [toolbox_mutate(copy.deepcopy(holder))[0] for _ in range(size)]
        else:
            trees = [random_tree(pset, init_min, init_max, rules) for _ in range(size)]
        population.append([Candidate(genes.Gene(point, tree)) for tree in trees])
    counts = {"evaluations": 0, "candidates": 0}

    def run(batch, prefix=()):
        values = evaluate([*prefix, *([*base, c.gene] for c in batch)])
        counts["evaluations"] += 1
        counts["candidates"] += len(batch)
        if len(values) != len(prefix) + len(batch):
            raise ValueError(f"evaluate returned {len(values)} fitnesses for {len(batch)} entries")
        for c, value in zip(batch, values[len(prefix) :], strict=True):
            c.fitness = tuple(value)
        return values[: len(prefix)]

    (baseline,) = run([c for sub in population for c in sub], prefix=[base])
    baseline = tuple(baseline)
    best, best_generation, generation = None, 0, 0
    options = (cxpb, mutpb, context_chance, step)
    while True:
        for sub in population:
            for c in sub:
                if c.fitness > (baseline if best is None else best.fitness):
                    best, best_generation = c, generation
        if generation - best_generation >= patience:
            stopped = "patience"
            break
        if generation >= max_generations:
            stopped = "max_generations"
            break
        generation += 1
        moving = generation > fixed_generations
        toolbox = breeding_toolbox(pset, spec, toolbox_mutate, moving, options, rules)
        new = []
        for sub in population:
            elite = max(sub, key=lambda c: c.fitness)  # max keeps the first of equals
            new.append([elite, *vary(sub, toolbox, size - 1, cxpb, mutpb, invalidate=forget)])
        run([c for sub in new for c in sub[1:]])
        population = new
    report = {
        "generations": generation,
        **counts,
        "baseline": baseline,
        "best_fitness": None if best is None else best.fitness,
        "best_generation": best_generation if best is not None else None,
        "succeeded": best is not None,
        "stopped": stopped,
        "point": None if best is None else list(best.gene.point),
    }
    if best is None:
        return individual, report
    return _new_individual(individual, genes.Gene(best.gene.point, best.gene.tree)), report
