"""Introns: the nodes of a program never evaluated over a batch of battles.

The hit counts of :func:`soldier_deap.engine.play.play` (``hit_counts=True``)
say how often each node was evaluated. A node with count 0 never ran in those
battles, and neither did anything below it, so any subtree in its place plays
those battles the same way. :func:`simplify` replaces each *maximal*
never-evaluated subtree (one whose parent did run) by the simplest node of its
type that has no side effects (:data:`SIMPLEST`): the constant 0.0 for a
number (an ADF body never called becomes 0.0), ``NOTHING`` for an action,
``I_AM_HURT`` for a condition, ``MY_POSITION`` for a cell (typed set).

Parameter nodes are never introns on their own: they belong to their parent,
and their hit count is their parent's. The root RETURN is never replaced.
The simplified program plays the *same battles* (same seed, same indices)
identically; on other battles it may not, since a branch that never ran there
may run elsewhere.
"""

from dataclasses import dataclass

from deap import gp

from soldier_deap.programs import sets
from soldier_deap.review.listing import describe, is_parameter

SIMPLEST = {
    sets.Number: None,  # the float constant 0.0, made per set by sets.constant
    sets.Action: "NOTHING",
    sets.Bool: "I_AM_HURT",
    sets.Cell: "MY_POSITION",
}
"""The side-effect-free replacement of a never-evaluated subtree, by its type."""


@dataclass
class Intron:
    """A node never evaluated over the batch.

    Attributes:
        index: The node's index in the tree (prefix order, as hit counts are).
        name: Its DEAP name (``CONSTANT`` for a float constant).
        label: Its readable label (:func:`soldier_deap.review.listing.node_label`).
        depth: Its depth as DEAP counts it (the root RETURN at 0).
        body: ``"main"`` or ``"ADF1"`` .. ``"ADF4"``: the root child it lies in.
        root: Index of the maximal never-evaluated subtree that holds it
            (``root == index`` for that subtree's top node).
        size: Number of tree nodes of its subtree, parameters included.
    """

    index: int
    name: str
    label: str
    depth: int
    body: str
    root: int
    size: int


def _check(tree, counts):
    if len(counts) != len(tree):
        raise ValueError(f"{len(counts)} hit counts for a tree of {len(tree)} nodes")


def find_introns(tree, counts):
    """Return the nodes of ``tree`` never evaluated, as :class:`Intron` records.

    Args:
        tree: A program (``gp.PrimitiveTree`` with the RETURN root).
        counts: ``int [len(tree)]`` hit counts in tree order over a batch of battles.

    Returns:
        One :class:`Intron` per non-parameter node other than the root whose
        count is 0, in tree order.
    """
    _check(tree, counts)
    introns, current = [], None  # current: slice of the maximal subtree being walked
    for info in describe(tree)[1:]:
        if counts[info.index] != 0:
            continue
        span = tree.searchSubtree(info.index)
        if current is None or not current.start <= info.index < current.stop:
            current = span
        node = tree[info.index]
        introns.append(
            Intron(
                info.index,
                node.name,
                info.label,
                info.depth,
                info.body,
                current.start,
                span.stop - span.start,
            )  # fmt: skip
        )
    return introns


def simplest_node(pset, type_):
    """Return the simplest side-effect-free node of ``pset`` returning ``type_``."""
    if type_ not in SIMPLEST:
        raise ValueError(f"no side-effect-free replacement for type {type_.__name__}")
    name = SIMPLEST[type_]
    return sets.constant(pset, 0.0) if name is None else pset.mapping[name]


def simplify(tree, pset, counts):
    """Return a copy of ``tree`` with each maximal never-evaluated subtree replaced.

    Args:
        tree: A program of ``pset``.
        pset: Its primitive set.
        counts: ``int [len(tree)]`` hit counts over a batch of battles.

    Returns:
        A new ``gp.PrimitiveTree``: every subtree whose top node has count 0
        (and whose parent ran) is one node of :data:`SIMPLEST`; everything
        else is kept. It plays the battles of the batch identically.
    """
    _check(tree, counts)
    nodes, i = [tree[0]], 1
    while i < len(tree):
        node = tree[i]
        if counts[i] == 0 and not is_parameter(node):
            nodes.append(simplest_node(pset, node.ret))
            i = tree.searchSubtree(i).stop
        else:
            nodes.append(node)
            i += 1
    return gp.PrimitiveTree(nodes)


def intron_stats(tree, pset, counts):
    """Return sizes before and after :func:`simplify` as a ``dict``.

    Keys: ``nodes``, ``height`` (of ``tree``), ``intron_nodes`` (tree nodes in
    never-evaluated subtrees, parameters included), ``subtrees`` (maximal
    never-evaluated subtrees), ``simplified_nodes``, ``simplified_height``.
    """
    introns = find_introns(tree, counts)
    roots = [i for i in introns if i.root == i.index]
    simple = simplify(tree, pset, counts)
    return {
        "nodes": len(tree),
        "height": tree.height,
        "intron_nodes": sum(i.size for i in roots),
        "subtrees": len(roots),
        "simplified_nodes": len(simple),
        "simplified_height": simple.height,
    }


def intron_report(tree, pset, counts):
    """Return a readable report of the never-evaluated nodes and the sizes before/after.

    Args:
        tree: A program of ``pset``.
        pset: Its primitive set.
        counts: ``int [len(tree)]`` hit counts over a batch of battles.

    Returns:
        Text: a summary line, one line per never-evaluated node (index, depth,
        body, label, indented under the top of its subtree), and the sizes of
        the simplified program.
    """
    introns = find_introns(tree, counts)
    stats = intron_stats(tree, pset, counts)
    share = stats["intron_nodes"] / stats["nodes"]
    lines = [
        f"never evaluated: {len(introns)} nodes in {stats['subtrees']} subtrees, "
        f"{stats['intron_nodes']} of {stats['nodes']} tree nodes ({share:.0%}, parameters "
        f"included) over {int(counts[0]):,} runs"
    ]
    if introns:
        lines.append(f"{'index':>6} {'depth':>5}  {'body':<5} node")
        depth_of = {i.index: i.depth for i in introns}
        for intron in introns:
            indent = "  " * (intron.depth - depth_of[intron.root])
            size = f"  (top of {intron.size} node{'s' * (intron.size != 1)})"
            top = size if intron.root == intron.index else ""
            lines.append(
                f"{intron.index:>6} {intron.depth:>5}  {intron.body:<5} {indent}{intron.label}{top}"
            )
    lines.append(
        f"simplified: {stats['nodes']} -> {stats['simplified_nodes']} nodes, "
        f"height {stats['height']} -> {stats['simplified_height']}"
    )
    return "\n".join(lines) + "\n"
