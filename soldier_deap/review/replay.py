"""Replays: a battle log drawn with matplotlib (Agg, no screen), as a GIF or a PNG strip.

A panel shows one step of a log (:mod:`.battle_log`): the walls, the rooms
shaded by letter, both soldiers (``G`` blue, ``B`` red) with an arrow for the
facing and the 135-degree sight cone (radius :data:`SIGHT_RADIUS`, clipped to
the cells the soldier sees, stronger while it sees the other), the paths so
far, the good soldier's stacks (IWG cells as green diamonds, IHB as purple
squares), this step's shots (a line from the shooter's cell to the target's; a
short dashed line for a shot at an enemy out of sight) and hits (a yellow
star), and above the map the step counter, health and actions.
"""

import math
import os

import numpy as np

from soldier_deap import codes, rng
from soldier_deap.arena import get_arena, parse_map
from soldier_deap.atomic import save_figure

SIGHT_RADIUS = 6.0
HALF_CONE = 67.5
GOOD, BAD = "#1f5fbf", "#c62828"
_WALL, _NO_ROOM = (0.23, 0.23, 0.25), (0.96, 0.96, 0.96)
# room shades: pale, and neither blue nor red, so that both soldiers' cones show on them
_ROOMS = ("#ece6d3", "#dcefd6", "#fbf3c6", "#e5e0ee", "#d6eee8", "#f1e3cf", "#e3ecc8", "#eadfe6")
_HEALTH = ("healthy", "injured", "dead")
GIF_PANEL = (5.0, 5.75, 96)  # inches wide, high, dpi: 480 x 552 pixels
STRIP_PANEL = (3.5, 4.25, 100)  # 350 x 425 pixels per panel of a strip


def log_map(events):
    """Return the :class:`~soldier_deap.arena.Map` a log was played on (from its header)."""
    header = events[0]["header"]
    return parse_map(header["map_text"], name=header["map"], source=f"log map {header['map']}")


def battle_label(events):
    """Return a one-line description of a log's battle (behaviour, map, seed, index)."""
    h = events[0]["header"]
    index = h["battle"]
    first = rng.TEST_FIRST_BATTLE
    name = f"2**40+{index - first}" if index >= first else str(index)
    return (
        f"{h['source'] or h['set'] + ' program'}, map {h['map']}, seed {h['seed']}, battle {name}"
    )


def _sees(event, who, other):
    return f", sees {other}" if event.get(f"{who}_sees") and event[who][3] < codes.DEAD else ""


class _Panel:
    """One axes showing a log's steps: a static map, and the soldiers redrawn per step."""

    def __init__(self, fig, rect, arena, events, label):
        self.events, self.label, self.fig, self.rect = events, label, fig, rect
        self.arena, game_map = arena, arena.map
        left, bottom, width, height = rect
        fig_w, fig_h = fig.get_size_inches()
        self.font = height * fig_h / STRIP_PANEL[1]  # font scale: 1 in a strip's panel
        side = min(0.96 * width * fig_w, 0.745 * height * fig_h)  # inches, below 4 text lines
        left += (width - side / fig_w) / 2
        self.ax = ax = fig.add_axes((left, bottom + 0.015 * height, side / fig_w, side / fig_h))
        ax.set_xlim(-0.5, codes.SIZE - 0.5)
        ax.set_ylim(codes.SIZE - 0.5, -0.5)
        ax.set_xticks([])
        ax.set_yticks([])
        from matplotlib.colors import to_rgb

        rooms, floor = game_map.rooms, np.full((codes.SIZE, codes.SIZE, 3), _NO_ROOM)
        walls = np.zeros((codes.SIZE, codes.SIZE, 4))
        walls[game_map.grid == codes.WALL] = (*_WALL, 1.0)
        for r in np.unique(rooms[rooms > 0]):
            floor[rooms == r] = to_rgb(_ROOMS[(int(r) - 1) % len(_ROOMS)])
            ys, xs = np.nonzero(rooms == r)
            i = np.argmin((xs - xs.mean()) ** 2 + (ys - ys.mean()) ** 2)
            ax.text(xs[i], ys[i], chr(64 + int(r)), ha="center", va="center",
                    fontsize=18 * self.font, color="0.55", alpha=0.5, zorder=0.5)  # fmt: skip
        extent = (-0.5, codes.SIZE - 0.5, codes.SIZE - 0.5, -0.5)
        ax.imshow(floor, extent=extent, interpolation="nearest", zorder=0)
        ax.imshow(walls, extent=extent, interpolation="nearest", zorder=2)
        self.artists = []

    def _add(self, artist):
        self.artists.append(artist)
        return artist

    def _soldier(self, state, colour, letter, sees):
        from matplotlib.patches import Circle, Wedge  # imported here: matplotlib is slow to load

        x, y, facing, health = state
        ax, dx, dy = self.ax, codes.DX[facing], codes.DY[facing]
        angle = math.degrees(math.atan2(dy, dx))
        alpha = 0.0 if health >= codes.DEAD else (0.42 if sees else 0.22)
        cone = Wedge((x, y), SIGHT_RADIUS, angle - HALF_CONE, angle + HALF_CONE, color=colour,
                     alpha=alpha, lw=0, zorder=1)  # fmt: skip
        self._add(ax.add_patch(cone))
        cone.set_clip_path(self._seen_cells(x, y, facing), ax.transData)
        face = "0.6" if health >= codes.DEAD else colour
        edge = "orange" if health == codes.INJURED else "white"
        self._add(ax.add_patch(Circle((x, y), 0.45, fc=face, ec=edge, lw=2, zorder=4)))
        self._add(ax.text(x, y, letter, ha="center", va="center", color="white",
                          fontsize=7 * self.font, fontweight="bold", zorder=5))  # fmt: skip
        if health >= codes.DEAD:
            self._add(ax.plot([x], [y], "kx", ms=12, mew=2.5, zorder=6)[0])
            return
        norm = math.hypot(dx, dy)
        tip = (x + 1.1 * dx / norm, y + 1.1 * dy / norm)
        arrow = dict(arrowstyle="-|>", color=colour, lw=1.8, shrinkA=6, shrinkB=0)
        self._add(ax.annotate("", xy=tip, xytext=(x, y), arrowprops=arrow, zorder=5))

    def _shots(self, k):
        if k == 0:
            return
        ax, now, before = self.ax, self.events[k], self.events[k - 1]
        g, b = before["good"][:2], before["bad"][:2]
        norm = math.hypot(b[0] - g[0], b[1] - g[1]) or 1.0
        ox, oy = 0.12 * (b[1] - g[1]) / norm, -0.12 * (b[0] - g[0]) / norm  # two lines side by side
        if now["good_shot"]:
            if now.get("good_aimed", True):
                line = ax.plot([g[0] + ox, b[0] + ox], [g[1] + oy, b[1] + oy], color=GOOD, lw=2,
                               zorder=3)  # fmt: skip
                self._add(line[0])
            else:  # a shot at an enemy out of sight: only a sound
                dx, dy = codes.DX[now["good"][2]], codes.DY[now["good"][2]]
                end = (g[0] + 1.6 * dx, g[1] + 1.6 * dy)
                line = ax.plot([g[0], end[0]], [g[1], end[1]], "--", color=GOOD, lw=1.8, zorder=3)
                self._add(line[0])
        if now["bad_shot"]:
            line = ax.plot(
                [b[0] - ox, g[0] - ox], [b[1] - oy, g[1] - oy], color=BAD, lw=2, zorder=3
            )
            self._add(line[0])
        for hit, (x, y) in ((now["good_hit"], b), (now["bad_hit"], g)):
            if hit:  # a burst behind the soldier hit, where it stood when hit
                star = ax.plot([x], [y], "*", ms=30 * self.font, mfc="yellow", mec="black",
                               zorder=3.5)  # fmt: skip
                self._add(star[0])

    def _seen_cells(self, x, y, facing):
        """The cells a soldier at ``(x, y)`` facing ``facing`` sees, its own, as one Path."""
        from matplotlib.path import Path

        arena = self.arena
        cell = int(arena.cell_of[y, x])
        cells = np.concatenate([np.flatnonzero(arena.sees[facing - 1, cell]), [cell]])
        corners = np.array([(-0.5, -0.5), (0.5, -0.5), (0.5, 0.5), (-0.5, 0.5), (0, 0)])
        xy = arena.cell_xy[cells].astype(float)
        vertices = (xy[:, None, :] + corners[None]).reshape(-1, 2)
        square = [Path.MOVETO, Path.LINETO, Path.LINETO, Path.LINETO, Path.CLOSEPOLY]
        return Path(vertices, square * len(cells))

    def _status(self, k):
        now, last = self.events[k], self.events[-1]
        g, b = now["good"], now["bad"]
        top = self.rect[1] + self.rect[3]
        lines = [
            (self.label, "0.35", 6.5),
            (f"step {k}/{last['step']}   G {_HEALTH[g[3]]}{_sees(now, 'good', 'B')}   "
             f"B {_HEALTH[b[3]]}{_sees(now, 'bad', 'G')}", "black", 9),
        ]  # fmt: skip
        if k == 0:
            act = "start: neither sees the other"
        else:
            shot = " (hit)" if now["good_hit"] else " (miss)" if now["good_shot"] else ""
            act = f"G: {now['action']}{shot}   B: " + (
                ("shoots (hit)" if now["bad_hit"] else "shoots (miss)") if now["bad_shot"] else "-"
            )
        genes = self.events[0]["header"]["genes"]
        if k and len(genes) > 1:
            context = genes[now["gene"]]["context"]
            act += f"   gene {now['gene']}" + (f" ({context})" if isinstance(context, str) else "")
        lines.append((act, "black", 8))
        if k == len(self.events) - 1 and "outcome" in now:
            out = now["outcome"]
            lines.append((f"{out['result'].upper()} at step {out['steps']}", "darkred", 9))
        height = self.rect[3] * 0.055
        for i, (text, colour, size) in enumerate(lines):
            y = top - (i + 0.9) * height
            self._add(self.fig.text(self.rect[0] + 0.02 * self.rect[2], y, text, color=colour,
                                    fontsize=size * self.font, va="center"))  # fmt: skip

    def show(self, k):
        """Draw step ``k`` (an index into the log) with the paths of steps ``0..k``."""
        for artist in self.artists:
            artist.remove()
        self.artists = []
        ax, now = self.ax, self.events[k]
        for key, colour in (("good", GOOD), ("bad", BAD)):
            path = np.array([e[key][:2] for e in self.events[: k + 1]])
            if len(np.unique(path, axis=0)) > 1:
                line = ax.plot(path[:, 0], path[:, 1], "-o", color=colour, lw=1.2, ms=2,
                               alpha=0.55, zorder=3)  # fmt: skip
                self._add(line[0])
        for key, marker, colour in (("iwg_cells", "D", "green"), ("ihb_cells", "s", "purple")):
            cells = np.array(now.get(key, []), dtype=float).reshape(-1, 2)
            if len(cells):
                dots = ax.plot(cells[:, 0], cells[:, 1], marker, mfc="none", mec=colour, ms=5,
                               mew=1.2, ls="none", zorder=3)  # fmt: skip
                self._add(dots[0])
        self._soldier(now["bad"], BAD, "B", now.get("bad_sees", False))
        self._soldier(now["good"], GOOD, "G", now.get("good_sees", False))
        self._shots(k)
        self._status(k)


def _figure(width, height, dpi):
    from matplotlib.backends.backend_agg import FigureCanvasAgg
    from matplotlib.figure import Figure

    fig = Figure(figsize=(width, height), dpi=dpi, facecolor="white")
    FigureCanvasAgg(fig)
    return fig


def _rgb(fig):
    from PIL import Image

    fig.canvas.draw()
    return Image.fromarray(np.asarray(fig.canvas.buffer_rgba())[..., :3].copy())


def save_gif(path, events, arena=None, interval=250, hold=2000):
    """Draw a battle log as an animated GIF, one frame per step plus the start.

    Args:
        path: The ``.gif`` file to write (atomically).
        events: The log, ``list[dict]`` as :func:`.battle_log.battle_log` returns it.
        arena: The :class:`~soldier_deap.arena.Arena` (default: the log's map's).
        interval: Milliseconds a frame is shown.
        hold: Milliseconds the last frame is shown.

    Returns:
        The number of frames (``len(events)``); each is 480 x 552 pixels.
    """
    width, height, dpi = GIF_PANEL
    fig = _figure(width, height, dpi)
    arena = arena or get_arena(log_map(events))
    panel = _Panel(fig, (0, 0, 1, 1), arena, events, battle_label(events))
    frames = []
    for k in range(len(events)):
        panel.show(k)
        frames.append(_rgb(fig).quantize(colors=128))
    durations = [interval] * (len(frames) - 1) + [hold]
    tmp = f"{os.fspath(path)}.tmp{os.getpid()}.gif"
    frames[0].save(tmp, save_all=True, append_images=frames[1:], duration=durations, loop=0)
    os.replace(tmp, path)
    return len(frames)


def check_steps(events, steps):
    """Return ``steps`` as a list of ints, or raise ``ValueError`` if one is not in the log."""
    last = len(events) - 1
    steps = [int(s) for s in steps]
    bad = [s for s in steps if not 0 <= s <= last]
    if not steps or bad:
        raise ValueError(
            f"the battle ended at step {last}: steps must be in 0..{last}, got "
            f"{', '.join(map(str, bad)) or 'none'}"
        )
    return steps


def default_steps(events, panels=8):
    """Return up to ``panels`` steps spread evenly from the start to the end of a log."""
    last = len(events) - 1
    return sorted({round(i * last / (panels - 1)) for i in range(panels)})


def save_strip(path, events, steps, arena=None, columns=4):
    """Draw chosen steps of a battle log as a grid of panels in one PNG.

    Args:
        path: The ``.png`` file to write (atomically).
        events: The log, ``list[dict]``.
        steps: The steps to draw (ints in ``0..last step``), in panel order.
        arena: The :class:`~soldier_deap.arena.Arena` (default: the log's map's).
        columns: Panels per row (at most; fewer when there are fewer panels).

    Returns:
        ``(width, height)`` in pixels: ``350 * columns`` by ``425 * rows``.
    """
    steps = check_steps(events, steps)
    columns = max(1, min(columns, len(steps)))
    rows = -(-len(steps) // columns)
    width, height, dpi = STRIP_PANEL
    fig = _figure(width * columns, height * rows, dpi)
    arena, label = arena or get_arena(log_map(events)), battle_label(events)
    for i, k in enumerate(steps):
        row, col = divmod(i, columns)
        rect = (col / columns, 1 - (row + 1) / rows, 1 / columns, 1 / rows)
        _Panel(fig, rect, arena, events, label).show(k)
    save_figure(fig, path, dpi=dpi, format="png")
    return int(width * columns * dpi), int(height * rows * dpi)
