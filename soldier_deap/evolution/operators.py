"""Variation operators for soldier programs, in DEAP's style.

Each operator is a small function that changes its arguments in place and
returns them as a tuple, as DEAP's ``gp.cxOnePoint`` and ``gp.mutUniform`` do.
They differ from DEAP's in two ways that soldier programs need: the RETURN root
is never replaced (it is the only node of its type), and every changed tree is
repaired (an ADF call that lands in an ADF body becomes 0.0, RULES 7). Size
and height limits (:func:`limit`) behave exactly as two of DEAP's
``gp.staticLimit`` decorators, random draws included, at a fraction of the
cost; :func:`clone` is DEAP's ``toolbox.clone`` (a deep copy) for trees,
without walking the nodes (they are immutable and shared, as DEAP shares them).

DEAP's operators draw from the global ``random`` module; the algorithm seeds it
from the run's explicit state before each generation, so a run is reproducible.
"""

import copy
import functools
import random

import numpy as np
from deap import gp

from soldier_deap.engine.jit import njit
from soldier_deap.programs import sets
from soldier_deap.programs.sets import within_limits  # noqa: F401 - its home is sets
from soldier_deap.programs.shape import height
from soldier_deap.scores import Tally

_IMMUTABLE = (type(None), bool, int, float, str, bytes, Tally)


def _read_only(value):
    # a numpy array marked read-only, as evaluation marks each battle's case scores
    # (it replaces them on the next evaluation and never writes into them)
    return isinstance(value, np.ndarray) and not value.flags.writeable


def clone(individual):
    """Return a copy of ``individual`` that shares nothing mutable with it.

    For a ``gp.PrimitiveTree`` (a ``creator`` individual) it equals DEAP's
    ``copy.deepcopy``: a new list of the same node objects (DEAP's deep copy of
    a tree shares the nodes too), a new fitness with the same values, and the
    other attributes copied (immutable ones, such as the ``tally``, and read-only
    numpy arrays, such as lexicase's ``cases``, shared).
    Anything else is deep-copied. Register it as ``toolbox.clone``.
    """
    if not isinstance(individual, gp.PrimitiveTree):
        return copy.deepcopy(individual)
    cls = individual.__class__
    new = list.__new__(cls)
    list.extend(new, individual)
    attributes = {}
    for name, value in individual.__dict__.items():
        if name == "fitness":
            # DEAP's Fitness.__deepcopy__ builds a new one and copies ``wvalues``;
            # its __init__ re-checks the class's weights (an ABC isinstance: a tenth
            # of variation), so the copy skips it and takes the instance's attributes
            fitness = value.__class__.__new__(value.__class__)
            fitness.__dict__.update(value.__dict__)
            value = fitness
        elif not isinstance(value, _IMMUTABLE) and not _read_only(value):
            value = copy.deepcopy(value)
        attributes[name] = value
    new.__dict__.update(attributes)
    return new


def cxSubtree(tree1, tree2, pset):  # noqa: N802 - DEAP's naming
    """Swap a random subtree of ``tree1`` with one of the same type in ``tree2``.

    Both trees are changed in place and repaired; returns ``(tree1, tree2)``.
    Parameters only ever swap with parameters of the same kind, since the two
    subtrees' roots have the same type. This is DEAP's ``gp.cxOnePoint`` but for
    one thing: DEAP draws the type from a ``set`` of type objects, whose order
    follows their memory addresses and so differs from process to process; here
    the common types are sorted by name, so a seed fixes the result everywhere.
    """
    if len(tree1) < 2 or len(tree2) < 2:
        return tree1, tree2
    # one attribute read a node, then array work: a per-node Python loop was a third
    # of a paper-preset generation
    rets1, rets2 = [node.ret for node in tree1], [node.ret for node in tree2]
    depths1, depths2 = _depths(tree1), _depths(tree2)
    common = sorted(set(rets1[1:]) & set(rets2[1:]), key=lambda t: t.__name__)
    if common:
        type_ = random.choice(common)
        span1 = _span(depths1, _random_position(rets1, type_))
        span2 = _span(depths2, _random_position(rets2, type_))
        tree1[span1], tree2[span2] = tree2[span2], tree1[span1]
        heights = (
            _swapped_height(depths1, span1, depths2, span2),
            _swapped_height(depths2, span2, depths1, span1),
        )
        if tree1[0].name == tree2[0].name == "RETURN":
            # both were whole programs, so only what came in can need repair
            _repair_inserted(tree1, pset, depths1, span1.start, span2.stop - span2.start)
            _repair_inserted(tree2, pset, depths2, span2.start, span1.stop - span1.start)
        else:
            repair(tree1, pset)
            repair(tree2, pset)
    else:
        heights = (int(depths1.max()), int(depths2.max()))
        repair(tree1, pset)
        repair(tree2, pset)
    for tree, tree_height in zip((tree1, tree2), heights, strict=True):
        _KNOWN_HEIGHTS[id(tree)] = (len(tree), tree_height)  # repair keeps the shape
    return tree1, tree2


def repair(tree, pset):
    """:func:`soldier_deap.programs.sets.repair` in one pass over the nodes; returns ``tree``.

    The same replacements (a :class:`~soldier_deap.programs.sets.ParameterChoice`
    by its parameter's terminal, an ADF call in an ADF body by the constant 0.0)
    and the same errors; a tree without five complete children is left to
    ``sets.repair``.
    """
    if not tree or tree[0].name != "RETURN":
        return sets.repair(tree, pset)  # raises
    primitive, terminal, choice, adfs = gp.Primitive, gp.Terminal, sets.ParameterChoice, _ADFS
    child, need = 0, 0  # which child of the root the node is in (1: main tree); nodes it lacks
    for i in range(1, len(tree)):
        node = tree[i]
        if need == 0:
            child += 1
            need = 1
        cls = node.__class__
        arity = node.arity if cls is primitive or not isinstance(node, terminal) else 0
        need += arity - 1
        if cls is not primitive and cls is not terminal and isinstance(node, choice):
            tree[i] = sets.parameter(pset, node.ret, node.value)
        elif 2 <= child <= 5 and node.name in adfs:
            tree[i] = sets.constant(pset, 0.0)
    if child < 5 or need != 0:
        return sets.repair(tree, pset)
    return tree


def _repair_inserted(tree, pset, depths, start, length):
    # :func:`repair` of a repaired program into which crossover put ``length`` nodes at
    # ``start`` (``depths``: the node depths from before): ADF calls that came into an
    # ADF body become 0.0 (crossover moves no ParameterChoice, which generators make)
    if np.count_nonzero(depths[1 : start + 1] == 1) < 2:
        return  # the swap is in the main tree
    for i in range(start, start + length):
        if tree[i].name in _ADFS:
            tree[i] = sets.constant(pset, 0.0)


_ADFS = frozenset(sets.ADF_NAMES)
_KNOWN_HEIGHTS = {}
"""``id(tree) -> (len, height)`` of the trees the variation running in :func:`limit` made."""


def _random_position(rets, type_):
    """A random node of type ``type_`` but the root: DEAP's draw, without the list.

    DEAP draws ``random.choice`` of the list of those nodes' indices, in order;
    ``random.choice`` draws an index below the sequence's length and nothing
    else, so a ``range`` of the count draws the same; ``list.count`` and
    ``list.index`` then scan in C (types compare by identity).
    """
    count = rets.count(type_) - (rets[0] is type_)
    at = 0
    for _ in range(random.choice(range(count)) + 1):
        at = rets.index(type_, at + 1)
    return at


def _depths(tree):
    """``int64[len(tree)]``: the depth of each node (the root at 0).

    :func:`soldier_deap.programs.shape.depths` as an array, by a numba loop:
    variation reads the depths of every parent.
    """
    arities = np.fromiter([node.arity for node in tree], np.int64, len(tree))
    return _depth_kernel(arities)


@njit
def _depth_kernel(arities):
    # arities: int64[N] of a prefix tree; returns int64[N] depths
    depths = np.empty(arities.shape[0], dtype=np.int64)
    pending = np.empty(arities.shape[0] + 1, dtype=np.int64)  # depths of the nodes to come
    pending[0] = 0
    size = 1
    for i in range(arities.shape[0]):
        size -= 1
        depth = pending[size]
        depths[i] = depth
        for _ in range(arities[i]):
            pending[size] = depth + 1
            size += 1
    return depths


def _span(depths, index):
    """The slice of the subtree rooted at ``index`` (``tree.searchSubtree(index)``)."""
    after = np.flatnonzero(depths[index + 1 :] <= depths[index])
    return slice(index, index + 1 + int(after[0]) if after.size else len(depths))


def _swapped_height(depths, span, other_depths, other_span):
    """Height of a tree (node depths ``depths``) once ``span`` holds the other's ``other_span``."""
    outside = int(depths[: span.start].max())  # the root is outside
    if span.stop < len(depths):
        outside = max(outside, int(depths[span.stop :].max()))
    inserted = int(other_depths[other_span].max()) - int(other_depths[other_span.start])
    return max(outside, int(depths[span.start]) + inserted)


def mutSubtree(tree, expr, pset):  # noqa: N802
    """Replace a random subtree of ``tree`` (never the root) by ``expr(pset, type_)``.

    ``expr`` is a DEAP generator bound to its heights, e.g.
    ``functools.partial(gp.genGrow, min_=0, max_=3)``. Returns ``(tree,)``.
    """
    index = random.randrange(1, len(tree))
    span = tree.searchSubtree(index)
    tree[span] = expr(pset=pset, type_=tree[index].ret)
    repair(tree, pset)
    return (tree,)


def mutInsert(tree, expr, pset):  # noqa: N802
    """Wrap a random subtree of ``tree`` (never the root) in a new primitive; ``(tree,)``.

    DEAP's ``gp.mutInsert`` but for the new node's other children, grown by
    ``expr(pset, type_)`` (DEAP's are single terminals): the subtree becomes one
    child of a primitive that takes and returns its type, so behaviour that
    already pays is kept and put under a new condition, e.g. a ``SHOOT`` becomes
    ``IF(cond, SHOOT, other)``. A subtree whose type no primitive both takes
    and returns is replaced instead (:func:`mutSubtree`).
    """
    index = random.randrange(1, len(tree))
    type_ = tree[index].ret
    wrappers = [p for p in pset.primitives[type_] if type_ in p.args and p.name != "RETURN"]
    if not wrappers:
        return mutSubtree(tree, expr, pset)
    wrapper = random.choice(wrappers)
    position = random.choice([i for i, arg in enumerate(wrapper.args) if arg is type_])
    span = tree.searchSubtree(index)
    new = [wrapper]
    for i, arg in enumerate(wrapper.args):
        new.extend(tree[span] if i == position else expr(pset=pset, type_=arg))
    tree[span] = new
    repair(tree, pset)
    return (tree,)


def mutShrink(tree, pset):  # noqa: N802
    """Replace a random primitive of ``tree`` by one of its children of its type; ``(tree,)``.

    DEAP's ``gp.mutShrink`` (the root and parameters never go): the program
    loses a node and its other children, the opposite of :func:`mutInsert`. A
    tree with no such primitive is returned unchanged.
    """
    rets = [node.ret for node in tree]
    spots = [i for i in range(1, len(tree)) if tree[i].arity and rets[i] in tree[i].args]
    if not spots:
        return (tree,)
    index = random.choice(spots)
    depths = _depths(tree)
    children, child = [], index + 1
    for _ in range(tree[index].arity):
        end = _span(depths, child).stop
        if rets[child] is rets[index]:
            children.append(slice(child, end))
        child = end
    keep = random.choice(children)
    tree[_span(depths, index)] = tree[keep]
    return (tree,)


def mutMixed(tree, expr, pset, parameter_mutation):  # noqa: N802
    """One mutation of ``tree`` of several kinds; returns ``(tree,)``.

    A parameter with probability ``parameter_mutation`` (:func:`mutParameter`),
    else, with equal chances, :func:`mutSubtree`, :func:`mutInsert` or
    :func:`mutShrink`. Insert and shrink change a program's shape without
    throwing away what it does (a new condition around a subtree, or a condition
    taken away), the small steps a subtree replacement rarely makes.
    """
    if random.random() < parameter_mutation:
        return mutParameter(tree, pset)
    kind = random.randrange(3)
    if kind == 0:
        return mutSubtree(tree, expr, pset)
    if kind == 1:
        return mutInsert(tree, expr, pset)
    return mutShrink(tree, pset)


def mutSubtreeOrParameter(tree, expr, pset, parameter_mutation):  # noqa: N802
    """A parameter with probability ``parameter_mutation``, else :func:`mutSubtree`; ``(tree,)``.

    The mutation of every run before ``--mutation`` existed (its draws kept).
    """
    if random.random() < parameter_mutation:
        return mutParameter(tree, pset)
    return mutSubtree(tree, expr, pset)


MUTATIONS = {"subtree": mutSubtreeOrParameter, "mixed": mutMixed}
"""Name -> ``f(tree, expr, pset, parameter_mutation) -> (tree,)``, for ``GPConfig.mutation``."""


def mutParameter(tree, pset):  # noqa: N802
    """Give one parameter or float constant of ``tree`` a new random value; ``(tree,)``.

    A tree with neither is returned unchanged.
    """
    spots = [i for i, node in enumerate(tree) if node.arity == 0 and _is_value(node)]
    if not spots:
        return (tree,)
    i = random.choice(spots)
    node = tree[i]
    if node.ret in sets.PARAMETER_TYPES:
        tree[i] = random.choice(pset.terminals[node.ret])
    else:
        tree[i] = sets.constant(pset, sets.random_constant())
    return (tree,)


def _is_value(node):
    return node.ret in sets.PARAMETER_TYPES or node.name == sets.CONSTANT


def limit(rules):
    """Return DEAP decorators that keep a variation's parents when it breaks ``rules``' limits.

    Use as ``toolbox.decorate("mate", *limit(rules))``. The one decorator
    returned does what ``gp.staticLimit(key=len, max_value=rules.max_nodes)``
    then ``gp.staticLimit(key=height, max_value=rules.max_height)`` (stacked in
    that order by ``toolbox.decorate``) do, with the same draws from the global
    ``random``: a child over the size limit becomes a random copy of a parent as
    it was before the variation, then a child over the height limit does; but
    the parents are copied once (with :func:`clone`) instead of deep-copied
    twice, and each child's height is computed once, only when needed: a
    crossover child's comes from the depths :func:`cxSubtree` walked anyway.
    """
    max_nodes, max_height = rules.max_nodes, rules.max_height

    def decorator(function):
        @functools.wraps(function)
        def wrapper(*args, **kwargs):
            kept = [clone(ind) for ind in args]  # as the size check's copies
            _KNOWN_HEIGHTS.clear()
            try:
                children = list(function(*args, **kwargs))
                known = dict(_KNOWN_HEIGHTS)
            finally:
                _KNOWN_HEIGHTS.clear()
            replaced = False
            for i, child in enumerate(children):
                if len(child) > max_nodes:
                    children[i] = random.choice(kept)
                    replaced = True
            kept_height = [clone(ind) for ind in kept] if replaced else kept
            for i, child in enumerate(children):
                if len(child) - 1 <= max_height:
                    continue  # no taller than its length allows
                size, tall = known.get(id(child), (None, None))
                if size != len(child):  # not one the variation measured
                    tall = height(child)
                if tall > max_height:
                    children[i] = random.choice(kept_height)
            return children

        return wrapper

    return (decorator,)
