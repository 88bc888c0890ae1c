"""Pictures of a battle: a text grid (``"ansi"``) and an RGB image (``"rgb_array"``).

Both show the map, the cells in each soldier's sight cone (its facing as it is
now) and the soldiers with their facings and health. Plain numpy: no plotting
library is needed.
"""

import numpy as np

from soldier_deap import codes

CELL_PIXELS = 16
"""Pixels on a side of one cell of :func:`render_rgb` (an image is 336 x 336)."""

WALL, FLOOR = (64, 64, 64), (236, 233, 222)
CONE = {"good": (196, 216, 250), "bad": (250, 212, 200)}
BOTH_CONES = (222, 202, 232)
COLOUR = {"good": (30, 80, 210), "bad": (205, 40, 30)}
DEAD_COLOUR = (20, 20, 20)
HEALTH_NAMES = ("healthy", "injured", "dead")
_LETTER = {"good": "G", "bad": "B"}
_CONE_CHAR = {"good": ":", "bad": "~"}


def _soldiers(battle):
    return {"good": battle.good, "bad": battle.bad}


def _cone_masks(battle, cones):
    """Return ``{name: bool [n]}``: the floor cells each named soldier sees now."""
    soldiers = _soldiers(battle)
    arena = battle.arena
    return {name: arena.sees[soldiers[name].facing - 1, soldiers[name].cell] for name in cones}


def render_ansi(battle, cones=("good",)):
    """Return the battle as text: 21 lines of the grid, then one line per soldier.

    ``#`` wall, ``.`` floor, ``:`` (``~``) a cell the good (bad) soldier sees,
    ``*`` one both see; ``G``/``B`` a soldier, lower case when injured, ``X`` dead.
    """
    arena = battle.arena
    masks = _cone_masks(battle, cones)
    rows = [["#" if v == codes.WALL else "." for v in row] for row in arena.map.grid]
    for cell in range(arena.n):
        marks = [_CONE_CHAR[name] for name, mask in masks.items() if mask[cell]]
        if marks:
            x, y = arena.xy(cell)
            rows[y][x] = marks[0] if len(marks) == 1 else "*"
    lines = []
    for name, soldier in _soldiers(battle).items():
        x, y = arena.xy(soldier.cell)
        letter = _LETTER[name]
        rows[y][x] = ("X", letter.lower(), letter)[2 - min(soldier.health, 2)]
        lines.append(
            f"{name} {letter} at ({x}, {y}) facing {codes.DIRECTION_NAMES[soldier.facing]}, "
            f"{HEALTH_NAMES[min(soldier.health, 2)]}"
        )
    header = f"step {battle.t}/{battle.rules.steps}"
    return "\n".join(["".join(row) for row in rows] + [header, *lines]) + "\n"


def render_rgb(battle, cones=("good",), cell_pixels=CELL_PIXELS):
    """Return the battle as an image: ``uint8 [21 * cell_pixels, 21 * cell_pixels, 3]``.

    Walls dark, floor light, sight cones tinted (blue the good soldier's, red
    the bad one's); a soldier is a disc in its colour (paler when injured, black
    when dead) with a tick towards its facing (white on the disc,
    black beyond).
    """
    arena, px = battle.arena, int(cell_pixels)
    grid = np.asarray(arena.map.grid)
    colours = np.where((grid == codes.WALL)[..., None], WALL, FLOOR).astype(np.uint8)
    masks = _cone_masks(battle, cones)
    count = np.zeros(arena.n, dtype=np.int64)
    for mask in masks.values():
        count += mask
    for cell in np.flatnonzero(count):
        x, y = arena.xy(cell)
        names = [name for name, mask in masks.items() if mask[cell]]
        colours[y, x] = BOTH_CONES if len(names) > 1 else CONE[names[0]]
    image = np.repeat(np.repeat(colours, px, axis=0), px, axis=1)
    yy, xx = np.mgrid[0:px, 0:px] + 0.5
    centre = px / 2.0
    disc = (yy - centre) ** 2 + (xx - centre) ** 2 <= (0.34 * px) ** 2
    for name, soldier in _soldiers(battle).items():
        x, y = arena.xy(soldier.cell)
        patch = image[y * px : (y + 1) * px, x * px : (x + 1) * px]
        colour = np.array(COLOUR[name], dtype=np.float64)
        if soldier.health == codes.INJURED:
            colour = (colour + 255.0) / 2.0
        elif soldier.health >= codes.DEAD:
            colour = np.array(DEAD_COLOUR, dtype=np.float64)
        patch[disc] = colour.astype(np.uint8)
        dx, dy = codes.DX[soldier.facing], codes.DY[soldier.facing]
        norm = np.hypot(dx, dy)
        for s in np.linspace(0.0, 0.5 * px, 2 * px):  # the facing: white on the disc, then black
            for wide in (0.0, 0.7):
                i = int(np.clip(centre + (s * dy + wide * dx) / norm, 0, px - 1))
                j = int(np.clip(centre + (s * dx - wide * dy) / norm, 0, px - 1))
                patch[i, j] = 255 if disc[i, j] else 0
    return image
