"""Readable listings of programs: one node per line, indented by depth.

A node's parameters (register index, relative direction, threshold, distance,
DO mode) are typed constant children in the tree (RULES 7); the listing shows
them by their meaning next to their node instead of as children::

    main:
       1  IFGTZ                                      82,078
       2    TURN_LEFT                                82,078
      ...
      34    PUSH_TARGET_POSITION ahead-right (1), 19 cells

The left column is the node's index in the tree (DEAP's prefix order, the
order of hit counts); the optional right column is how often the node was
evaluated over a batch of battles (:func:`soldier_deap.engine.play.play` with
``hit_counts=True``). :func:`describe` gives the same structure as data, for
the intron report and the tree picture.
"""

from dataclasses import dataclass, field

from soldier_deap import contexts
from soldier_deap.programs import sets

RELATIVE = ("ahead", "ahead-right", "right", "behind-right", "behind", "behind-left", "left",
            "ahead-left")  # fmt: skip
"""Names of the relative directions 0..7 (eighths of a turn clockwise of the facing)."""

BODIES = ("main", "ADF1", "ADF2", "ADF3", "ADF4")
"""Names of the root's five children, as :attr:`NodeInfo.body` gives them."""

_ENEMY_REGISTERS = {0: "enemy's last x", 1: "enemy's last y", 2: "enemy's last facing"}


@dataclass
class NodeInfo:
    """One node of a program that is not a parameter.

    Attributes:
        index: The node's index in the tree (prefix order).
        depth: Its depth as DEAP counts it (the root RETURN at 0).
        body: ``"root"`` for RETURN, else the root child it lies in (:data:`BODIES`).
        label: Its name with its parameters' meanings, or the number of a constant.
        children: Indices of its children that are not parameters.
        parameters: Indices of its parameter children.
    """

    index: int
    depth: int
    body: str
    label: str
    children: list = field(default_factory=list)
    parameters: list = field(default_factory=list)


def is_parameter(node):
    """Return whether a tree node is an integer parameter (a child folded into its parent)."""
    return node.arity == 0 and node.ret in sets.PARAMETER_TYPES


def _number(value):
    text = repr(float(value))
    return text if len(text) <= 10 else f"{value:.6g}"


def parameter_text(name, values):
    """Return the meaning of a node's parameter ``values`` (ints), e.g. ``"x > 12"``."""
    if name in ("STORE_IN_REGISTER", "RECALL_REGISTER"):
        (register,) = values
        extra = _ENEMY_REGISTERS.get(register) if name == "RECALL_REGISTER" else None
        return f"register {register}" + (f" ({extra})" if extra else "")
    if name == "DISTANCE_IN_DIRECTION":
        return f"relative direction {RELATIVE[values[0]]} ({values[0]})"
    if name in ("PUSH_TARGET_POSITION", "TARGET_POSITION"):
        direction, distance = values
        return f"{RELATIVE[direction]} ({direction}), {distance} cell{'s' * (distance != 1)}"
    if name in ("DO_TWO", "DO_THREE"):
        return "one child at random" if values[0] == 1 else "all children, the largest value"
    if name in ("IFXGT", "X_GT", "IFYGT", "Y_GT"):
        return f"{'x' if 'X' in name else 'y'} > {values[0]}"
    return " ".join(str(v) for v in values)


def node_label(tree, index):
    """Return the label of ``tree[index]``: its name and parameters, or a constant's number."""
    node = tree[index]
    if node.arity == 0:
        if node.name == sets.CONSTANT:
            return _number(node.value)
        return node.name if not is_parameter(node) else str(node.value)
    values, i = [], index + 1
    for _ in range(node.arity):
        if is_parameter(tree[i]):
            values.append(int(tree[i].value))
            i += 1
        else:
            i = tree.searchSubtree(i).stop
    return f"{node.name} {parameter_text(node.name, values)}" if values else node.name


def describe(tree):
    """Return the :class:`NodeInfo` of every non-parameter node of ``tree``, in tree order."""
    infos, by_index = [], {}
    stack = []  # (parent index, children left), as the prefix order opens them
    for i, node in enumerate(tree):
        parent = stack[-1][0] if stack else None
        if stack:
            stack[-1][1] -= 1
        depth = len(stack)
        if parent is None:
            body = "root"
        elif parent == 0:
            body = BODIES[sum(1 for c in by_index[0].children)]
        else:
            body = by_index[parent].body
        if is_parameter(node):
            by_index[parent].parameters.append(i)
        else:
            info = NodeInfo(i, depth, body, node_label(tree, i))
            if parent is not None:
                by_index[parent].children.append(i)
            infos.append(info)
            by_index[i] = info
        if node.arity:
            stack.append([i, node.arity])
        while stack and stack[-1][1] == 0:
            stack.pop()
    return infos


def _check_counts(tree, counts):
    if counts is not None and len(counts) != len(tree):
        raise ValueError(f"{len(counts)} hit counts for a tree of {len(tree)} nodes")


def listing(tree, pset, counts=None):
    """Return a readable listing of a program, one node per line.

    Args:
        tree: A program (``gp.PrimitiveTree`` with the RETURN root) of ``pset``.
        pset: Its primitive set (its name heads the listing).
        counts: Optional ``int [len(tree)]`` hit counts in tree order, as
            :func:`~soldier_deap.engine.play.play` returns them; printed in a
            right column, ``0 never`` for nodes never evaluated.

    Returns:
        The listing: a header, then the main tree and each ADF body under its
        own label (``main:``, ``ADF1 body:`` ...), nodes indented by depth.
    """
    _check_counts(tree, counts)
    infos = describe(tree)
    lines, rows = [], []
    width = len(str(len(tree) - 1))
    header = f"program ({getattr(pset, 'set_name', 'unknown')} set): "
    header += f"{len(tree)} nodes, height {tree.height}"
    if counts is not None:
        header += f"; hit counts over the batch ({int(counts[0]):,} runs)"
    lines.append((header, None))
    for info in infos[1:]:
        if info.depth == 1:
            title = "main:" if info.body == "main" else f"{info.body} body:"
            if counts is not None and info.body != "main" and counts[info.index] == 0:
                title += " (never called)"
            lines.append((title, None))
        text = f"{info.index:>{width + 2}}  {'  ' * (info.depth - 1)}{info.label}"
        lines.append((text, info.index))
        rows.append(text)
    if counts is None:
        return "\n".join(text for text, _ in lines) + "\n"
    column = max(len(text) for text in rows) + 4
    out = []
    for text, index in lines:
        if index is None:
            out.append(text)
            continue
        count = int(counts[index])
        shown = f"{count:,}" if count else "0 never"
        out.append(f"{text:<{column}}{shown:>13}")
    return "\n".join(out) + "\n"


def gene_order(behaviour):
    """Return, for each tree the engine plays, its index in ``behaviour.trees`` (file order).

    :meth:`Behaviour.for_arena` puts the genes of rooms (letters sorted, ``.``
    last) and stages (:data:`soldier_deap.contexts.STAGES`) in the selector's
    order; hit counts of a play come in that order.
    """
    labels = behaviour.contexts_
    if behaviour.context is None or behaviour.context.has_points:
        return list(range(len(behaviour.trees)))
    if behaviour.context.kind == "stages":
        wanted = [s for s in contexts.STAGES if s in labels]
    else:
        wanted = sorted(label for label in labels if label != ".") + ["."] * ("." in labels)
    return [labels.index(label) for label in wanted]


def _context_text(behaviour, i):
    if behaviour.context.has_points:
        point = " ".join(_number(v) for v in behaviour.contexts_[i])
        return f"point {point} ({behaviour.context.to_text()})"
    kind = "stage" if behaviour.context.kind == "stages" else "room"
    return f"{kind} {behaviour.contexts_[i]}"


def behaviour_listing(behaviour, counts=None):
    """Return the listing of a loaded behaviour: one program, or one block per gene.

    Args:
        behaviour: A :class:`~soldier_deap.programs.files.Behaviour`.
        counts: Optional hit counts: for one program an array (or a list of one
            array); for genes a list of arrays, one per gene in the order the
            engine plays them (the trees of ``behaviour.for_arena(arena)``,
            which is :func:`gene_order`), as ``play`` returns them.

    Returns:
        The text: for genes, each gene's context then its listing, in file order.
    """
    pset = behaviour.pset()
    trees = behaviour.trees
    if counts is not None and not isinstance(counts, (list, tuple)):
        counts = [counts]
    if counts is not None and len(counts) != len(trees):
        raise ValueError(f"hit counts of {len(counts)} genes for {len(trees)} genes")
    if behaviour.context is None:
        return listing(trees[0], pset, counts[0] if counts is not None else None)
    by_file = [None] * len(trees)
    if counts is not None:
        for played, file_index in enumerate(gene_order(behaviour)):
            by_file[file_index] = counts[played]
    blocks = [f"{behaviour.source}: {len(trees)} genes, context {behaviour.context.to_text()}"]
    for i, tree in enumerate(trees):
        blocks.append(f"== gene {i + 1}, {_context_text(behaviour, i)} ==")
        blocks.append(listing(tree, pset, by_file[i]).rstrip("\n"))
    return "\n".join(blocks) + "\n"
