"""A program drawn as a tree, to PNG with matplotlib (Agg backend, no Graphviz).

The layout is a simple tidy one: the leaves are spaced left to right, each in a
slot as wide as its box, and every parent is centred over its children (its
subtree is widened when its own box is wider than its children). Parameters
are folded into their parent's label, as in :mod:`soldier_deap.review.listing`.
With hit counts, each box is shaded by ``log(1 + count)`` (a colormap, with a
colorbar in counts), and the nodes never evaluated are grey and hatched.

Small trees get horizontal two-line labels (name, then the parameters' meaning).
When those would not fit the figure at a legible size, the labels are turned
upright (one slot per leaf as wide as a line of text). The figure is scaled
down to at most :data:`MAX_INCHES`, fonts with it; the resolution rises for a
scaled-down figure, within :data:`MAX_PIXELS` a side.
"""

import math
import os

from soldier_deap.review.listing import describe, parameter_text

FONT = 8.0
"""Font size of the labels before any scaling down, in points."""

MAX_INCHES = (40.0, 24.0)
"""Largest figure, width and height in inches."""

MIN_INCHES = (5.0, 3.0)
"""Smallest drawing area, width and height in inches (a small tree is centred in it)."""

MAX_PIXELS = 6000
"""Largest side of the PNG in pixels."""

CMAP = "viridis"
NEVER_COLOUR = "#d9d9d9"
_MARGINS = (0.4, 1.6, 0.8, 0.3)  # left, right (colorbar), top (title), bottom, inches
_CHAR = 0.6  # advance of a monospace character, in ems


def _lines(tree, info):
    node = tree[info.index]
    if not info.parameters:
        return [info.label]
    values = [int(tree[i].value) for i in info.parameters]
    return [node.name, parameter_text(node.name, values)]


def _boxes(tree, infos, upright):
    """Text and box size (width, height) in points of each node, by index.

    A child of the root is at least as wide as its body's name above it.
    """
    text, size = {}, {}
    for info in infos:
        lines = _lines(tree, info)
        if upright:
            text[info.index] = " ".join(lines)
            wide, high = 1.5 * FONT, len(text[info.index]) * _CHAR * FONT + 0.4 * FONT
        else:
            chars = max(len(line) for line in lines)
            text[info.index] = "\n".join(lines)
            wide, high = chars * _CHAR * FONT + FONT, len(lines) * 1.2 * FONT + 0.6 * FONT
        size[info.index] = (max(wide, 2.8 * FONT) if info.depth == 1 else wide, high)
    return text, size


def _layout(by_index, size, gap):
    """Return x centres: leaves in slots left to right, parents centred over their children."""
    x, cursor = {}, [0.0]

    def place(i):
        info, start = by_index[i], cursor[0]
        need = size[i][0] + gap
        if not info.children:
            x[i] = start + need / 2
            cursor[0] = start + need
            return [i]
        members = [i]
        for child in info.children:
            members += place(child)
        x[i] = (x[info.children[0]] + x[info.children[-1]]) / 2
        span = cursor[0] - start
        if span < need:
            for m in members:
                x[m] += (need - span) / 2
            cursor[0] = start + need
        return members

    place(0)
    return x, cursor[0]


def _levels(infos, size, gap=2.5 * FONT):
    """Return y centres by depth (downwards from 0) and the total height, in points."""
    heights = {}
    for info in infos:
        heights[info.depth] = max(heights.get(info.depth, 0.0), size[info.index][1])
    y, top = {}, 0.0
    for depth in sorted(heights):
        y[depth] = -(top + heights[depth] / 2)
        top += heights[depth] + gap
    return y, top


def _count_ticks(high):
    ticks = [0] + [10**k for k in range(int(math.log10(high)) + 1)] if high >= 1 else [0]
    if high > ticks[-1] * 2:
        ticks.append(int(high))
    return ticks


def _geometry(tree, infos):
    """Lay a tree out: label texts, box sizes, centres, extent and scale, in points."""
    by_index = {info.index: info for info in infos}
    text, size = _boxes(tree, infos, upright=False)
    x, width = _layout(by_index, size, 0.8 * FONT)
    _, height = _levels(infos, size)
    room = (MAX_INCHES[0] - _MARGINS[0] - _MARGINS[1], MAX_INCHES[1] - _MARGINS[2] - _MARGINS[3])
    upright = min(room[0] * 72 / width, room[1] * 72 / height) < 0.75
    if upright:
        text, size = _boxes(tree, infos, upright=True)
        x, width = _layout(by_index, size, 0.3 * FONT)
    y_of, height = _levels(infos, size)
    levels = max(info.depth for info in infos)
    if levels and width > 3 * height:  # a wide, flat tree: spread its levels
        extra = min((width / 3 - height) / levels, 5.5 * FONT)
        y_of, height = _levels(infos, size, 2.5 * FONT + extra)
    scale = min(1.0, room[0] * 72 / width, room[1] * 72 / height)
    return {"text": text, "size": size, "x": x, "y": y_of, "width": width, "height": height,
            "upright": upright, "scale": scale}  # fmt: skip


def _style(counts, i, cmap, norm):
    """Box properties and text colour of node ``i``."""
    if counts is None:
        return {"fc": "#cfe2f3", "ec": "0.3"}, "black"
    if counts[i] == 0:
        return {"fc": NEVER_COLOUR, "ec": "0.6", "hatch": "//"}, "0.2"
    rgba = cmap(norm(math.log1p(float(counts[i]))))
    luminance = 0.299 * rgba[0] + 0.587 * rgba[1] + 0.114 * rgba[2]
    return {"fc": rgba, "ec": "0.2"}, "black" if luminance > 0.5 else "white"


def _nodes(ax, infos, g, counts, cmap, norm):
    """Draw the edges, the boxes and the body labels; return the never-evaluated indices."""
    x, y_of, size, scale = g["x"], g["y"], g["size"], g["scale"]
    font, turn = FONT * scale, 90 if g["upright"] else 0
    for info in infos:
        i, y = info.index, y_of[info.depth]
        for child in info.children:
            ax.plot([x[i], x[child]], [y, y_of[info.depth + 1]], color="0.45", lw=0.6 * scale,
                    zorder=1)  # fmt: skip
        if info.depth == 1:
            ax.text(x[i], y + size[i][1] / 2 + 0.3 * FONT, info.body, fontsize=font * 0.9,
                    style="italic", ha="center", va="bottom", zorder=3,
                    bbox={"fc": "white", "ec": "none", "pad": 0.5})  # fmt: skip
        box, ink = _style(counts, i, cmap, norm)
        box.update(boxstyle=f"round,pad={0.15 if g['upright'] else 0.3}", lw=0.5 * scale)
        ax.text(x[i], y, g["text"][i], ha="center", va="center", fontsize=font,
                family="monospace", rotation=turn, color=ink, bbox=box, zorder=2)  # fmt: skip
    return [info.index for info in infos if counts is not None and counts[info.index] == 0]


def draw_tree(tree, counts, path, title=None):
    """Draw a program as a tree to a PNG file (written atomically).

    Args:
        tree: A program (``gp.PrimitiveTree`` with the RETURN root) of any set.
        counts: ``None``, or ``int [len(tree)]`` hit counts in tree order, as
            :func:`~soldier_deap.engine.play.play` returns them with ``hit_counts``.
        path: The PNG file to write.
        title: The figure's title (default: the node count and the runs counted).

    Returns:
        A ``dict``: ``drawn`` (indices of the nodes drawn: all but parameters),
        ``never`` (indices drawn as never evaluated), ``upright`` (whether the
        labels were turned upright), ``pixels`` (width, height of the PNG).
    """
    import matplotlib

    matplotlib.use("Agg")
    import matplotlib.pyplot as plt
    from matplotlib import cm, colors
    from matplotlib.patches import Patch
    from PIL import Image

    if counts is not None and len(counts) != len(tree):
        raise ValueError(f"{len(counts)} hit counts for a tree of {len(tree)} nodes")
    infos = describe(tree)
    g = _geometry(tree, infos)
    scale = g["scale"]
    inches = (max(g["width"] * scale / 72, MIN_INCHES[0]), max(g["height"] * scale / 72,
              MIN_INCHES[1]))  # fmt: skip
    fig_w, fig_h = inches[0] + _MARGINS[0] + _MARGINS[1], inches[1] + _MARGINS[2] + _MARGINS[3]
    dpi = min(max(100.0, 100.0 / scale), 200.0, MAX_PIXELS / fig_w, MAX_PIXELS / fig_h)
    cmap = matplotlib.colormaps[CMAP]
    high = float(max(counts)) if counts is not None else 0.0
    norm = colors.Normalize(0.0, max(math.log1p(high), 1e-9))
    tmp = f"{os.fspath(path)}.tmp{os.getpid()}.png"
    with matplotlib.rc_context({"hatch.linewidth": max(0.3, 0.6 * scale)}):
        fig = plt.figure(figsize=(fig_w, fig_h), dpi=dpi)
        ax = fig.add_axes([_MARGINS[0] / fig_w, _MARGINS[3] / fig_h, inches[0] / fig_w,
                           inches[1] / fig_h])  # fmt: skip
        half_w, half_h = inches[0] * 36 / scale, inches[1] * 36 / scale  # content centred
        ax.set_xlim(g["width"] / 2 - half_w, g["width"] / 2 + half_w)
        ax.set_ylim(-g["height"] / 2 - half_h, -g["height"] / 2 + half_h)
        ax.set_axis_off()
        never = _nodes(ax, infos, g, counts, cmap, norm)
        if counts is not None:
            bar_h = min(inches[1] * 0.8, 5.0)
            cax = fig.add_axes([1 - 1.1 / fig_w, _MARGINS[3] / fig_h, 0.2 / fig_w, bar_h / fig_h])
            bar = fig.colorbar(cm.ScalarMappable(norm=norm, cmap=cmap), cax=cax)
            ticks = _count_ticks(high)
            bar.set_ticks([math.log1p(t) for t in ticks], labels=[f"{t:,}" for t in ticks])
            bar.ax.tick_params(labelsize=7)
            bar.set_label("evaluations (log scale)", fontsize=7)
            never_patch = Patch(fc=NEVER_COLOUR, ec="0.6", hatch="//", label="never evaluated")
            fig.legend(
                handles=[never_patch],
                loc="lower left",
                fontsize=7,
                frameon=False,
                bbox_to_anchor=(1 - 1.5 / fig_w, (_MARGINS[3] + bar_h + 0.1) / fig_h),
            )
        runs = f", {int(counts[0]):,} runs" if counts is not None else ""
        fig.suptitle(title or f"program of {len(tree)} nodes{runs}", fontsize=10)
        fig.savefig(tmp, dpi=dpi)
        plt.close(fig)
    with Image.open(tmp) as image:
        pixels = image.size
    os.replace(tmp, path)
    return {"drawn": [info.index for info in infos], "never": never, "upright": g["upright"],
            "pixels": pixels}  # fmt: skip
