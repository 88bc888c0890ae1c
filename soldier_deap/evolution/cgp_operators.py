"""Variation operators of contextual GP (the paper's CGP), in DEAP's style.

A contextual individual is a list of :class:`~soldier_deap.genes.Gene` (in a
run a ``creator`` class subclassing ``list``, with a ``fitness``). As the
operators of :mod:`.operators`, these change their arguments in place, return
them as a tuple and draw from the global ``random`` module, which the
algorithm seeds from the run's own state. They do not touch ``fitness``: the
algorithm deletes the values of what it varied, as DEAP's ``varAnd`` does,
and clones before it varies: genes (and their trees) are changed in place and
may be shared between individuals (:func:`.specialize.specialize` returns a
shallow copy).

Contexts that do not evolve (``evolve_contexts=False``, or rooms and stages,
whose genes have no point) never change. Each operator records what it did in
``ind.last_variation`` (a plain dict) for tests and logs, when the individual
can take attributes.

Order of the draws (so a seed fixes the result): :func:`cxContextual` draws
the recipient, the recipient gene, the nearest-or-random coin, the random
donor gene (only when random), the subtree crossover's draws, then the
midpoint's boolean coins; :func:`mutGenes` draws the one-or-several coin, the
count and the genes (only when several), then per chosen gene in index order
the tree mutation's draws and the context coin (and the nudge's draws).
"""

import copy
import random

import numpy as np

from soldier_deap import contexts, genes
from soldier_deap.evolution import operators
from soldier_deap.programs import sets
from soldier_deap.programs.sets import within_limits
from soldier_deap.rules import DEFAULT_RULES


def nearest_gene(point, donor, spec, rules=DEFAULT_RULES):
    """Index of the gene of ``donor`` whose context point is nearest ``point``.

    The distance is the scaled L1 distance the engine's selector uses
    (:func:`soldier_deap.contexts.nearest`), ties to the gene listed first.
    """
    points = np.array([g.point for g in donor], dtype=np.float64)
    return contexts.nearest(points, contexts.space_scales(spec.space, rules), point)


def _record(ind, **what):
    # A plain list cannot take attributes; the record is only for those that can.
    try:
        ind.last_variation = what
    except AttributeError:
        pass


def cxContextual(  # noqa: N802 - DEAP's naming
    ind1, ind2, pset, spec, evolve_contexts=False, nearest_share=0.6, rules=DEFAULT_RULES
):
    """Contextual crossover: one gene of one parent receives code from a gene of the other.

    The recipient individual is drawn at random (the other, the donor, is left
    unchanged), then a recipient gene. The donor gene is, with probability
    ``nearest_share``, the one whose context is nearest the recipient gene's
    (:func:`nearest_gene` for points; the gene of the same index for rooms and
    stages, whose genes correspond one to one), otherwise a random one. The
    recipient gene's tree then undergoes subtree crossover
    (:func:`.operators.cxSubtree`) with a copy of the donor gene's tree; when the
    result breaks ``rules``' size limits the recipient keeps its old tree. With
    ``evolve_contexts`` and points, the recipient gene's point also moves to
    the midpoint of the two points (:func:`soldier_deap.genes.midpoint`),
    whether or not the tree changed: contexts have no size limit.

    Args:
        ind1: A contextual individual (list of genes).
        ind2: Another one, of the same context kind.
        pset: The primitive set of the trees (for the ADF repair).
        spec: The :class:`~soldier_deap.genes.ContextSpec` of both.
        evolve_contexts: Whether context points evolve.
        nearest_share: Probability of taking the nearest donor gene (paper: 60%).
        rules: The :class:`~soldier_deap.rules.Rules` holding the size limits.

    Returns:
        ``(ind1, ind2)``, the recipient changed in place. The recipient's
        ``last_variation`` is ``{"op": "cx", "recipient_gene": i, "donor_gene": j,
        "nearest": bool, "limited": bool}`` (``limited``: the tree was kept).
    """
    recipient, donor = (ind1, ind2) if random.random() < 0.5 else (ind2, ind1)
    i = random.randrange(len(recipient))
    gene = recipient[i]
    use_nearest = random.random() < nearest_share
    if not use_nearest:
        j = random.randrange(len(donor))
    elif spec.has_points:
        j = nearest_gene(gene.point, donor, spec, rules)
    else:
        j = i
    child = copy.deepcopy(gene.tree)
    operators.cxSubtree(child, copy.deepcopy(donor[j].tree), pset)
    limited = not within_limits(child, rules)
    if not limited:
        gene.tree = child
    if evolve_contexts and spec.has_points:
        gene.point = genes.midpoint(gene.point, donor[j].point, spec, random)
    _record(
        recipient, op="cx", recipient_gene=i, donor_gene=j, nearest=use_nearest, limited=limited
    )
    return ind1, ind2


def mutGenes(  # noqa: N802
    ind,
    mutate_tree,
    spec,
    evolve_contexts=False,
    several=0.5,
    context_chance=0.1,
    step=0.1,
    rules=DEFAULT_RULES,
):
    """Contextual mutation: mutate the tree of one gene, or of several at once.

    With probability ``1 - several`` one random gene is chosen; otherwise (when
    the individual has two genes or more) a count is drawn uniformly in
    ``2..len(ind)``, then that many distinct genes. The paper's reason: single
    changes are safer, but some fitter states are only reached by changing
    several genes together. Each chosen gene's tree is replaced by
    ``mutate_tree(tree)[0]``; with ``evolve_contexts`` and points, its point is
    also nudged (:func:`soldier_deap.genes.nudge`, a move of ``step`` scaled
    units) with probability ``context_chance``.

    Args:
        ind: A contextual individual (list of genes), changed in place.
        mutate_tree: ``mutate_tree(tree) -> (tree,)``, e.g. a GP toolbox's
            ``mutate``; it must keep the size limits itself (the toolbox's does).
        spec: The :class:`~soldier_deap.genes.ContextSpec` of ``ind``.
        evolve_contexts: Whether context points evolve.
        several: Probability of a several-gene mutation.
        context_chance: Per mutated gene, probability of nudging its point.
        step: Length of a nudge, in scaled units (1.0 = a dimension's range).
        rules: The :class:`~soldier_deap.rules.Rules` (bounds of the space).

    Returns:
        ``(ind,)``. ``ind.last_variation`` is ``{"op": "mut", "genes": [...],
        "moved": [...]}``: the indices mutated and those whose point moved.
    """
    n = len(ind)
    if random.random() < several and n >= 2:
        chosen = sorted(random.sample(range(n), random.randint(2, n)))
    else:
        chosen = [random.randrange(n)]
    moved = []
    for i in chosen:
        gene = ind[i]
        (gene.tree,) = mutate_tree(gene.tree)
        if evolve_contexts and spec.has_points and random.random() < context_chance:
            gene.point = genes.nudge(gene.point, spec, random, step=step, rules=rules)
            moved.append(i)
    _record(ind, op="mut", genes=chosen, moved=moved)
    return (ind,)


def cxTied(ind1, ind2, mate_tree):  # noqa: N802
    """Crossover of the warm start, where every gene of an individual holds one tree.

    The first genes' trees are crossed by ``mate_tree`` (e.g. a GP toolbox's
    ``mate``, which keeps the size limits) and each child's tree is copied into
    every gene of its individual, so the individuals stay tied: they behave as
    one program whatever the context, and the warm start is plain GP.

    Args:
        ind1: A contextual individual whose genes all hold the same tree.
        ind2: Another one.
        mate_tree: ``mate_tree(tree1, tree2) -> (tree1, tree2)``.

    Returns:
        ``(ind1, ind2)``, both changed in place (points untouched).
    """
    a, b = mate_tree(copy.deepcopy(ind1[0].tree), copy.deepcopy(ind2[0].tree))
    for ind, tree in ((ind1, a), (ind2, b)):
        for gene in ind:
            gene.tree = copy.deepcopy(tree)
        _record(ind, op="cx-tied")
    return ind1, ind2


def mutTied(ind, mutate_tree):  # noqa: N802
    """Mutation of the warm start: mutate the first gene's tree, copy it into every gene.

    Args:
        ind: A contextual individual whose genes all hold the same tree.
        mutate_tree: ``mutate_tree(tree) -> (tree,)``, e.g. a GP toolbox's ``mutate``.

    Returns:
        ``(ind,)``, changed in place (points untouched).
    """
    (tree,) = mutate_tree(copy.deepcopy(ind[0].tree))
    for gene in ind:
        gene.tree = copy.deepcopy(tree)
    _record(ind, op="mut-tied")
    return (ind,)


def random_tree(pset, min_=2, max_=6, rules=DEFAULT_RULES):
    """A random program of ``pset`` (DEAP's half-and-half, global ``random``) within the limits.

    A tree over ``rules``' limits is grown again, as the GP toolbox does (wide
    nodes can make full trees big).
    """
    while True:
        tree = sets.gen_program(pset, min_, max_)
        if within_limits(tree, rules):
            return tree


def genesFromRandom(  # noqa: N802
    n, pset, spec, rng_min=2, rng_max=6, arena=None, rules=DEFAULT_RULES
):
    """The genes of a new random contextual individual.

    Args:
        n: Number of genes; for rooms and stages it must equal the number of
            their labels (``spec.labels(arena)``), and ``None`` means that number.
        pset: The primitive set of the trees.
        spec: The :class:`~soldier_deap.genes.ContextSpec`.
        rng_min: Least height of the random trees.
        rng_max: Greatest height of the random trees.
        arena: The arena (needed for rooms, whose labels come from its map).
        rules: The :class:`~soldier_deap.rules.Rules` (limits, space bounds).

    Returns:
        A list of ``n`` :class:`~soldier_deap.genes.Gene`: random points
        (:func:`soldier_deap.genes.random_point`) for nearest contexts, ``None``
        otherwise; each tree from :func:`random_tree`. Draws from the global
        ``random``, gene by gene, point before tree.
    """
    if not spec.has_points:
        labels = spec.labels(arena)
        if n is None:
            n = len(labels)
        if n != len(labels):
            raise ValueError(f"{spec.kind} contexts need {len(labels)} genes, one a label, got {n}")
    elif n is None or n < 1:
        raise ValueError(f"a contextual individual needs at least one gene, got {n}")
    out = []
    for _ in range(n):
        point = genes.random_point(spec, random, rules) if spec.has_points else None
        out.append(genes.Gene(point, random_tree(pset, rng_min, rng_max, rules)))
    return out
