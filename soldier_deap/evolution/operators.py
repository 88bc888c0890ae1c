"""Variation operators for soldier programs, in DEAP's style.

Each operator is a small function that changes its arguments in place and
returns them as a tuple, as DEAP's ``gp.cxOnePoint`` and ``gp.mutUniform`` do.
They differ from DEAP's in two ways that soldier programs need: the RETURN root
is never replaced (it is the only node of its type), and every changed tree is
repaired (an ADF call that lands in an ADF body becomes 0.0, RULES 7). Size
limits are added with DEAP's own ``gp.staticLimit`` (see :func:`limit`).

DEAP's operators draw from the global ``random`` module; the algorithm seeds it
from the run's explicit state before each generation, so a run is reproducible.
"""

import operator
import random

from deap import gp

from soldier_deap.programs import sets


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
    types1, types2 = _positions_by_type(tree1), _positions_by_type(tree2)
    common = sorted(set(types1) & set(types2), key=lambda t: t.__name__)
    if common:
        type_ = random.choice(common)
        span1 = tree1.searchSubtree(random.choice(types1[type_]))
        span2 = tree2.searchSubtree(random.choice(types2[type_]))
        tree1[span1], tree2[span2] = tree2[span2], tree1[span1]
    sets.repair(tree1, pset)
    sets.repair(tree2, pset)
    return tree1, tree2


def _positions_by_type(tree):
    positions = {}
    for index, node in enumerate(tree[1:], 1):  # never the RETURN root
        positions.setdefault(node.ret, []).append(index)
    return positions


def mutSubtree(tree, expr, pset):  # noqa: N802
    """Replace a random subtree of ``tree`` (never the root) by ``expr(pset, type_)``.

    ``expr`` is a DEAP generator bound to its heights, e.g.
    ``functools.partial(gp.genGrow, min_=0, max_=3)``. Returns ``(tree,)``.
    """
    index = random.randrange(1, len(tree))
    span = tree.searchSubtree(index)
    tree[span] = expr(pset=pset, type_=tree[index].ret)
    sets.repair(tree, pset)
    return (tree,)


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

    Use as ``toolbox.decorate("mate", *limit(rules))``.
    """
    return (
        gp.staticLimit(key=len, max_value=rules.max_nodes),
        gp.staticLimit(key=operator.attrgetter("height"), max_value=rules.max_height),
    )
