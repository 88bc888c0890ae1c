"""The shape of a program: node depths and height of a prefix node list.

DEAP stores a tree as its nodes in prefix order, each knowing only its arity;
depths and heights are read off that list with a stack of the depths still to
come. These are the plain-Python statements, used where a tree is walked once
(the edit tables, the limits check); :mod:`soldier_deap.evolution.operators`
has a numba version of :func:`depths` for variation, which runs on every
offspring, and the tests hold the two equal.
"""


def depths(tree):
    """The depth of each node of ``tree`` (the root at 0), as a list of ints.

    Args:
        tree: A ``gp.PrimitiveTree`` or any prefix list of nodes with ``arity``.
    """
    out, pending = [], [0]
    for node in tree:
        depth = pending.pop()
        out.append(depth)
        pending.extend([depth + 1] * node.arity)
    return out


def height(tree):
    """The height of a prefix list of nodes: DEAP's ``tree.height``, faster.

    The root is at depth 0, as DEAP counts it; ``tree`` is a ``gp.PrimitiveTree``
    or any prefix list of nodes with ``arity``.
    """
    stack = [0]
    pop, extend = stack.pop, stack.extend
    best = 0
    for node in tree:
        depth = pop()
        if depth > best:
            best = depth
        arity = node.arity
        if arity:
            extend([depth + 1] * arity)
    return best
