"""Map files: parsing, validation and the shipped maps (RULES section 1).

A map file is 21 lines of 21 characters: ``#`` wall, ``.`` floor, a letter
``A``-``Z`` floor that belongs to that room. :func:`parse_map` turns such a
text into a :class:`Map` or raises a :class:`MapError` that names the line and
column of the fault (or says what is wrong with the map as a whole).

The exact geometry that validation needs (legal moves of RULES section 5 and
line of sight of RULES section 3) lives here too, so that :mod:`.tables`
computes its tables with the very same functions.
"""

from __future__ import annotations

import functools
import os
from dataclasses import dataclass, field
from importlib import resources
from pathlib import Path

import numpy as np

from ..atomic import InputFileError, read_input
from ..codes import DX, DY, FLOOR, SIZE, WALL

DEFAULT_MAP = "paper"
"""Name of the map used when none is given (RULES section 1)."""

_ROOM_CHARS = "ABCDEFGHIJKLMNOPQRSTUVWXYZ"
_EXPECTED = "expected '#', '.' or a letter A-Z"


class MapError(ValueError):
    """A map text that breaks RULES section 1.

    Attributes: ``source`` (file or label), ``line`` and ``column`` (1-based,
    ``None`` when the error is not about one place) and ``message`` (the text
    without the location prefix). ``str(err)`` is ``"source:line:column: message"``.
    """

    def __init__(self, message, source="<string>", line=None, column=None):
        self.message = message
        self.source = source
        self.line = line
        self.column = column
        where = str(source)
        if line is not None:
            where += f":{line}"
            if column is not None:
                where += f":{column}"
        super().__init__(f"{where}: {message}")


@dataclass(frozen=True)
class Map:
    """A validated map.

    - ``name``: short name (the shipped name, or a file's stem).
    - ``source``: where it came from (a path or a label), used in messages.
    - ``text``: the normalized text, 21 lines of 21 characters, each ending
      with a newline (LF); two maps with the same text play the same.
    - ``grid``: ``uint8 [21, 21]`` indexed ``[y, x]``, ``codes.WALL`` or ``codes.FLOOR``.
    - ``rooms``: ``uint8 [21, 21]`` indexed ``[y, x]``, 0 for no room (``.`` or a
      wall), 1..26 for the letters ``A``..``Z``.

    Both arrays are read-only. Maps compare and hash by name, source and text.
    """

    name: str
    source: str
    text: str = field(repr=False)
    grid: np.ndarray = field(repr=False, compare=False)
    rooms: np.ndarray = field(repr=False, compare=False)

    def __post_init__(self):
        for attr in ("grid", "rooms"):
            array = np.array(getattr(self, attr), dtype=np.uint8, copy=True)
            if array.shape != (SIZE, SIZE):
                raise ValueError(f"{attr} must have shape ({SIZE}, {SIZE}), not {array.shape}")
            array.setflags(write=False)
            object.__setattr__(self, attr, array)

    @property
    def room_letters(self):
        """Sorted tuple of the room letters present on the map (``tuple[str, ...]``)."""
        present = np.unique(self.rooms[self.rooms > 0])
        return tuple(_ROOM_CHARS[int(r) - 1] for r in present)

    @property
    def floor_count(self):
        """Number of floor cells (``int``)."""
        return int(np.count_nonzero(self.grid == FLOOR))


def legal_step(grid, x, y, direction):
    """Return whether a move from floor cell ``(x, y)`` in ``direction`` (1..8) is legal.

    ``grid`` is ``uint8 [21, 21]`` indexed ``[y, x]``. Judged on the map alone
    (RULES section 5): not into a wall, and not diagonally when both cells
    orthogonally beside the move (``(x+dx, y)`` and ``(x, y+dy)``) are walls; one
    wall there does not stop it. The other soldier is not considered.
    """
    dx, dy = DX[direction], DY[direction]
    tx, ty = x + dx, y + dy
    if not (0 <= tx < SIZE and 0 <= ty < SIZE) or grid[ty, tx] != FLOOR:
        return False
    if dx and dy and grid[y, x + dx] != FLOOR and grid[ty, x] != FLOOR:
        return False
    return True


def segments_clear(ax, ay, bx, by, wall_x, wall_y):
    """Return, for each segment between cell centres, whether no wall blocks it.

    ``ax, ay, bx, by`` are integer arrays of shape ``[P]`` (the centres of the
    segment ends); ``wall_x, wall_y`` integer arrays ``[W]`` (wall cells).
    Returns ``bool [P]``: True when the closed segment meets the interior of no
    wall's open unit square (RULES section 3).

    Exact integer arithmetic by the separating-axis test: the segment misses
    the open square around ``(wx, wy)`` when it lies weakly to one side of it on
    the x axis, the y axis or the segment's own normal. With integer ends the
    first two read ``max(ax, bx) < wx`` (or ``min > wx``), and the third
    ``2 * |cross(d, w - a)| >= |dx| + |dy|`` with ``d = b - a``; touching an edge or
    corner is weak, so it does not block.
    """
    ax, ay, bx, by = (np.asarray(v, dtype=np.int32)[:, None] for v in (ax, ay, bx, by))
    wx = np.asarray(wall_x, dtype=np.int32)[None, :]
    wy = np.asarray(wall_y, dtype=np.int32)[None, :]
    if wx.size == 0:
        return np.ones(ax.shape[0], dtype=bool)
    dx, dy = bx - ax, by - ay
    inside = (np.minimum(ax, bx) <= wx) & (wx <= np.maximum(ax, bx))
    inside &= (np.minimum(ay, by) <= wy) & (wy <= np.maximum(ay, by))
    cross = dx * (wy - ay) - dy * (wx - ax)
    inside &= 2 * np.abs(cross) < np.abs(dx) + np.abs(dy)
    return ~inside.any(axis=1)


def interior_walls(grid):
    """Return ``(x, y)`` int32 arrays ``[W]`` of the wall cells off the outer ring.

    Outer-ring walls can never block a segment between floor cells (they lie
    outside its bounding box), so line of sight only needs these.
    """
    wy, wx = np.nonzero(np.asarray(grid)[1:-1, 1:-1] != FLOOR)
    return (wx + 1).astype(np.int32), (wy + 1).astype(np.int32)


def _fail(message, source, line=None, column=None):
    raise MapError(message, source, line, column)


def _split_lines(text, source):
    if not isinstance(text, str):
        raise TypeError(f"map text must be str, not {type(text).__name__}")
    text = text.replace("\r\n", "\n")
    if text.endswith("\n"):
        text = text[:-1]
    lines = text.split("\n") if text else []
    for number, line in enumerate(lines, start=1):
        for column, char in enumerate(line, start=1):
            if char != "#" and char != "." and char not in _ROOM_CHARS:
                _fail(f"unexpected character {char!r} ({_EXPECTED})", source, number, column)
    if len(lines) != SIZE:
        line = SIZE + 1 if len(lines) > SIZE else len(lines) + 1
        what = "too many" if len(lines) > SIZE else "too few"
        _fail(f"{what} lines: {len(lines)} (expected {SIZE})", source, line)
    for number, line in enumerate(lines, start=1):
        if len(line) != SIZE:
            column = min(len(line), SIZE) + 1
            _fail(f"ragged line: {len(line)} characters (expected {SIZE})", source, number, column)
    return lines


def _components(grid):
    """Label the floor cells by connected component of legal moves (int32 [21,21], -1 wall)."""
    label = np.full((SIZE, SIZE), -1, dtype=np.int32)
    sizes = []
    for y0 in range(SIZE):
        for x0 in range(SIZE):
            if grid[y0, x0] != FLOOR or label[y0, x0] >= 0:
                continue
            comp = len(sizes)
            label[y0, x0] = comp
            stack, count = [(x0, y0)], 0
            while stack:
                x, y = stack.pop()
                count += 1
                for d in range(1, 9):
                    tx, ty = x + DX[d], y + DY[d]
                    if label[ty, tx] < 0 and legal_step(grid, x, y, d):
                        label[ty, tx] = comp
                        stack.append((tx, ty))
            sizes.append(count)
    return label, sizes


def _some_pair_hidden(grid):
    ys, xs = np.nonzero(grid == FLOOR)
    wall_x, wall_y = interior_walls(grid)
    for i in range(len(xs) - 1):
        rest = slice(i + 1, None)
        clear = segments_clear(
            np.full(len(xs) - i - 1, xs[i]), np.full(len(xs) - i - 1, ys[i]),
            xs[rest], ys[rest], wall_x, wall_y,
        )  # fmt: skip
        if not clear.all():
            return True
    return False


def parse_map(text, name="<string>", source="<string>"):
    """Parse and validate a map text (RULES section 1); return a :class:`Map`.

    ``text`` is 21 lines of 21 characters; CRLF line ends and one final newline
    are accepted. Raises :class:`MapError` for: any other character, a wrong
    number of lines, a ragged line, a missing outer wall cell (each naming its
    line and column), fewer than two floor cells, floor cells not all reachable
    from each other by legal moves (naming one cut-off cell), or no pair of floor
    cells out of sight of each other.
    """
    lines = _split_lines(text, source)
    grid = np.zeros((SIZE, SIZE), dtype=np.uint8)
    rooms = np.zeros((SIZE, SIZE), dtype=np.uint8)
    for y, line in enumerate(lines):
        for x, char in enumerate(line):
            if char == "#":
                grid[y, x] = WALL
            elif char != ".":
                rooms[y, x] = _ROOM_CHARS.index(char) + 1
    for y in range(SIZE):
        for x in range(SIZE):
            if (x in (0, SIZE - 1) or y in (0, SIZE - 1)) and grid[y, x] != WALL:
                _fail(
                    f"missing outer wall: {lines[y][x]!r} at x={x}, y={y} (the outer ring is '#')",
                    source, y + 1, x + 1,
                )  # fmt: skip
    floor = int(np.count_nonzero(grid == FLOOR))
    if floor < 2:
        _fail(f"the map has {floor} floor cell(s); at least 2 are needed", source)
    label, sizes = _components(grid)
    if len(sizes) > 1:
        main = int(np.argmax(sizes))
        ys, xs = np.nonzero((label >= 0) & (label != main))
        x, y = int(xs[0]), int(ys[0])
        cut = floor - sizes[main]
        _fail(
            f"floor cell x={x}, y={y} cannot be reached by legal moves from the other floor "
            f"cells ({cut} of {floor} floor cells are cut off from the largest connected area)",
            source, y + 1, x + 1,
        )  # fmt: skip
    if not _some_pair_hidden(grid):
        _fail(
            "every pair of floor cells has line of sight: the map needs at least one pair of "
            "floor cells out of sight of each other (to place the soldiers)",
            source,
        )
    normalized = "\n".join(lines) + "\n"
    return Map(name=name, source=source, text=normalized, grid=grid, rooms=rooms)


@functools.lru_cache(maxsize=64)
def _parse_cached(text, name, source):
    return parse_map(text, name=name, source=source)  # a Map is immutable: safe to share


def _maps_folder():
    return resources.files(__package__).joinpath("maps")


def shipped_maps():
    """Return the sorted names (``list[str]``) of the maps shipped with the package."""
    names = []
    for entry in _maps_folder().iterdir():
        if entry.name.endswith(".txt") and entry.is_file():
            names.append(entry.name[: -len(".txt")])
    return sorted(names)


def _decode(data, source):
    try:
        return data.decode("utf-8-sig")
    except UnicodeDecodeError as exc:
        raise MapError(f"not UTF-8 text ({exc.reason} at byte {exc.start})", source) from None


def load_map(name_or_path):
    """Load a map: a shipped name (see :func:`shipped_maps`) or a path to a map file.

    A string without a path separator or ``.txt`` suffix is first looked up
    among the shipped maps, then as a file. Returns a :class:`Map`; raises
    :class:`MapError` for an unknown name or a bad file and ``FileNotFoundError``
    for a missing file (both messages list the shipped names). A ``Map`` is
    returned as it is. The file is read as UTF-8 (a byte-order mark is dropped).
    """
    if isinstance(name_or_path, Map):
        return name_or_path
    text = os.fspath(name_or_path)
    looks_like_path = (
        isinstance(name_or_path, os.PathLike)
        or os.sep in text
        or (os.altsep is not None and os.altsep in text)
        or text.endswith(".txt")
    )
    if not looks_like_path:
        entry = _maps_folder().joinpath(text + ".txt")
        if text and entry.is_file():
            source = f"soldier_deap/arena/maps/{text}.txt"
            return _parse_cached(_decode(entry.read_bytes(), source), text, source)
        if not os.path.isfile(text):
            known = ", ".join(shipped_maps())
            raise MapError(f"unknown map {text!r}: not a shipped map ({known}) nor a file", text)
    path = Path(text)
    try:
        data = read_input(text, "map file", limit=2**20)
    except FileNotFoundError:
        known = ", ".join(shipped_maps())
        raise FileNotFoundError(f"map file not found: {text!r} (shipped maps: {known})") from None
    except InputFileError as error:  # a folder, a FIFO, a device, no permission...
        raise MapError(str(error).removeprefix(f"{text}: "), text) from None
    return _parse_cached(_decode(data, text), path.stem, text)
