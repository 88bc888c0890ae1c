"""The small edits round a program: every guard a short subtree can put on one of its leaves.

A champion of the search sits on a plateau whose way out, measured in
``docs/quality.md``, is one edit of several nodes made at once: every ``SHOOT``
becomes ``IF(OR(WE_SEE_EACH_OTHER, CLOSE(ENEMY_POSITION)), SHOOT,
MOVE_TO(ENEMY_POSITION))``, and each part of that edit alone loses. Subtree
mutation draws such an edit once in millions of tries; this module lists the
neighbourhood instead, so a local search (``evolution.polish``) can test it.

A *guard* of a leaf ``X`` of type ``T`` is a primitive returning ``T`` with
``X`` in one of its ``T`` slots and small subtrees in the others
(``IF(c, X, a)``, ``IF(c, a, X)``, ``IFGTZ(n, X, a)``, ``DO_TWO(m, n, X)``,
or in the untyped sets ``IF_WE_SEE_EACH_OTHER(X, a)``...). An edit puts one
guard in place of *every* leaf named ``X`` (one decision, as the hand-made
edit did). The subtrees are all trees of the set up to a small height, built
from its primitive set alone (no table of chosen subtrees), without float
constants and without parameters of more than two values, so the list does
not depend on the map or on what the search found before.
"""

import itertools

from deap import gp

from soldier_deap.programs.sets import ADF_NAMES, CONSTANT, Bool, ParameterChoice
from soldier_deap.programs.shape import depths
from soldier_deap.rules import DEFAULT_RULES

GUARD_SIZES = (2, 1, 4)
"""Default node counts of a guard's other slots: its own type's, other types', conditions'."""


def _terminals(pset, type_):
    out, seen = [], set()
    for t in pset.terminals.get(type_, []):
        if isinstance(t, type) or t.name in ADF_NAMES or t.name == CONSTANT:
            continue  # ephemerals, and the ADF calls a main program cannot make
        key = (t.name, getattr(t, "value", None))
        if key not in seen:  # parameter values listed twice to bias DEAP's draws
            seen.add(key)
            out.append(t)
    return out


def _primitives(pset, type_):
    return [
        p
        for p in pset.primitives.get(type_, [])
        if not isinstance(p, ParameterChoice) and p.name != "RETURN"
    ]


def _is_parameter(pset, type_):
    return type_ not in pset.primitives or all(
        isinstance(p, ParameterChoice) for p in pset.primitives[type_]
    )


def trees_of(pset, type_, size, pure=False):
    """All subtrees of ``type_`` of at most ``size`` nodes, as prefix node lists.

    Args:
        pset: A primitive set of ``soldier_deap.programs.sets``.
        type_: The return type (``sets.Action``, ``sets.Bool``, ``float``...).
        size: The largest node count.
        pure: Leave out the primitives that take a number (whose argument may
            turn or store: a condition made of the rest only looks).

    Returns:
        A list of lists of DEAP nodes, smallest first, in the set's order
        within a size. A parameter takes each of its values only when it has
        at most two (a DO node's mode); a primitive with a wider parameter is
        left out, as are float constants and ADF calls.
    """
    memo = {}
    return [t for n in range(1, size + 1) for t in _exactly(pset, type_, n, memo, pure)]


def _exactly(pset, type_, size, memo, pure):
    # the trees of exactly ``size`` nodes
    key = (type_, size)
    if key in memo:
        return memo[key]
    found = []
    if _is_parameter(pset, type_):
        values = _terminals(pset, type_)
        if size == 1 and len(values) <= 2:
            found = [[v] for v in values]
    elif size == 1:
        found = [[t] for t in _terminals(pset, type_)]
    else:
        for p in _primitives(pset, type_):
            if pure and float in p.args:
                continue
            for split in _splits(size - 1, len(p.args)):
                choices = [
                    _exactly(pset, a, n, memo, pure) for a, n in zip(p.args, split, strict=True)
                ]
                for parts in itertools.product(*choices):
                    found.append([p, *itertools.chain.from_iterable(parts)])
    memo[key] = found
    return found


def _splits(total, parts):
    # the ways to write ``total`` as ``parts`` positive counts, in order
    if parts == 1:
        yield (total,)
        return
    for first in range(1, total - parts + 2):
        for rest in _splits(total - first, parts - 1):
            yield (first, *rest)


def guards(pset, type_, sizes=GUARD_SIZES):
    """Every guard of a leaf of ``type_``: ``(primitive, slot, filled)`` triples.

    ``filled`` holds the prefix node lists of the primitive's other arguments
    in order, ``None`` at ``slot``, where the guarded leaf goes. ``sizes`` are
    the largest node counts of arguments of ``type_``, of other types, and of
    conditions (``sets.Bool``, made of the nodes that only look: ``pure``).
    """
    out = []
    for p in _primitives(pset, type_):
        for slot, arg in enumerate(p.args):
            if arg is not type_:
                continue
            choices = [
                [None] if i == slot else _slot_trees(pset, a, type_, sizes)
                for i, a in enumerate(p.args)
            ]
            out.extend((p, slot, parts) for parts in itertools.product(*choices))
    return out


def _slot_trees(pset, arg, type_, sizes):
    same, other, condition = sizes
    if arg is Bool:
        return trees_of(pset, arg, condition, pure=True)
    return trees_of(pset, arg, same if arg is type_ else other)


def guarded(leaf, guard):
    """The prefix node list of ``guard`` (a :func:`guards` triple) around ``leaf``."""
    p, _, parts = guard
    nodes = [p]
    for part in parts:
        nodes.extend([leaf] if part is None else part)
    return nodes


def _spliced(nodes, positions, new):
    # ``nodes`` with the one node at each of ``positions`` (ascending) replaced by ``new``
    out, previous = [], 0
    for i in positions:
        out += nodes[previous:i]
        out += new
        previous = i + 1
    out += nodes[previous:]
    return out


def replace_leaves(tree, name, nodes, rules=DEFAULT_RULES):
    """Return ``(new tree, count)``: every leaf ``name`` of ``tree`` replaced by ``nodes``.

    Args:
        tree: A ``gp.PrimitiveTree``.
        name: The name of a terminal of ``tree``.
        nodes: A prefix node list of the same type (it may contain the leaf).
        rules: Its height limit: a leaf whose replacement would pass it is kept.
    """
    room = rules.max_height - gp.PrimitiveTree(nodes).height
    positions = [
        i
        for i, (node, depth) in enumerate(zip(tree, depths(tree), strict=True))
        if node.arity == 0 and node.name == name and depth <= room
    ]
    return gp.PrimitiveTree(_spliced(list(tree), positions, nodes)), len(positions)


def leaf_edits(tree, pset, sizes=GUARD_SIZES, leaf_type=None, rules=DEFAULT_RULES):
    """Every guard edit of ``tree``: a list of ``(leaf name, guard nodes, new tree)``.

    Args:
        tree: A ``gp.PrimitiveTree`` of ``pset``.
        pset: Its primitive set.
        sizes: The guards' slot sizes (:data:`GUARD_SIZES`).
        leaf_type: Edit only the leaves of this type (the set's
            ``main_type``: its actions); ``None``, every non-parameter leaf.
        rules: The size and height limits.

    Each edit replaces all of one leaf name's occurrences (those the height
    limit leaves room for), in the order the names first occur in ``tree``,
    then the order of :func:`guards`. Edits that change nothing (the height
    limit) or pass the size limit are left out.
    """
    nodes, node_depths = list(tree), depths(tree)
    kinds = {}
    for node in nodes:
        if leaf_type is not None and node.ret is not leaf_type:
            continue
        if node.name == CONSTANT:
            continue  # constants of different values share a name
        if node.arity == 0 and not _is_parameter(pset, node.ret) and node.name not in kinds:
            kinds[node.name] = node
    table = {}
    out = []
    for name, leaf in kinds.items():
        if leaf.ret not in table:
            table[leaf.ret] = [
                (g, gp.PrimitiveTree(guarded(leaf, g)).height)
                for g in guards(pset, leaf.ret, sizes)
            ]
        at = [i for i, n in enumerate(nodes) if n.arity == 0 and n.name == name]
        for guard, height in table[leaf.ret]:
            positions = [i for i in at if node_depths[i] + height <= rules.max_height]
            new = guarded(leaf, guard)
            if positions and len(nodes) + (len(new) - 1) * len(positions) <= rules.max_nodes:
                out.append((name, new, gp.PrimitiveTree(_spliced(nodes, positions, new))))
    return out
