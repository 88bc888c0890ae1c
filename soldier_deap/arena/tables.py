"""Look-up tables of a map (RULES sections 3, 5 and 7), computed once and cached on disk.

:func:`get_arena` returns an :class:`Arena` whose attributes are read-only
numpy tables indexed by floor cell (cells are numbered ``0..n-1`` in row-major
order, ``y`` then ``x``). Tables are built once per map text, written as an
``.npz`` file in the cache folder (see :func:`cache_folder`), verified when read
back (map text, table version, sha256 of the array bytes) and kept in memory
for the life of the process.
"""

from __future__ import annotations

import hashlib
import math
import os
import tempfile
import warnings
from pathlib import Path

import numpy as np

from ..codes import DX, DY, FLOOR, SIZE
from .maps import DEFAULT_MAP, interior_walls, legal_step, load_map, parse_map, segments_clear

TABLE_VERSION = 3
"""Bumped whenever a table's meaning or layout changes; old cache files are then rebuilt."""

RAY_STEPS = 20
"""Length of the last axis of ``ray_cell`` (steps 0..19)."""

CACHE_ENV = "SOLDIER_DEAP_CACHE"
"""Environment variable naming the cache folder."""

TABLE_DTYPES = {
    "cell_xy": np.int16,
    "cell_of": np.int16,
    "room_of": np.uint8,
    "los": np.bool_,
    "sees": np.bool_,
    "toward": np.int8,
    "wall_dist": np.int8,
    "ray_cell": np.int16,
    "step_to": np.int16,
    "path_len": np.int16,
    "next_step": np.int8,
    "safe_cell": np.int16,
    "sneak_step": np.int8,
    "sneak_hidden": np.bool_,
    "hidden_start": np.int32,
    "hidden_cells": np.int16,
}
"""Name and dtype of every table, in the order of :meth:`Arena.arrays`."""

_META = ("_map_text", "_version", "_digest")
_TABLES = {}  # key -> dict of read-only tables, shared by the Arena objects of that map text
_ARENAS = {}  # (key, name, source) -> Arena
_WARNED = set()  # cache folders already warned about


def table_key(map_text):
    """Return the cache key of a normalized map text: sha256 hex (``str``) of text + version."""
    payload = f"{map_text}soldier-deap arena tables version {TABLE_VERSION}\n"
    return hashlib.sha256(payload.encode("utf-8")).hexdigest()


def direction_toward(vx, vy):
    """Return the direction 1..8 nearest the bearing of vectors ``(vx, vy)`` (y grows south).

    ``vx, vy`` are integer arrays of one shape; returns ``int8`` of that shape,
    0 where the vector is ``(0, 0)``. A bearing exactly half-way between two
    directions takes the clockwise one (RULES section 2). For integer vectors no
    bearing is ever half-way (``tan 22.5`` is irrational) and the nearest
    half-way line is more than 0.1 degree away, so float ``atan2`` is exact here.
    """
    vx = np.asarray(vx, dtype=np.float64)
    vy = np.asarray(vy, dtype=np.float64)
    bearing = np.degrees(np.arctan2(vx, -vy)) % 360.0  # clockwise from north
    k = np.floor(bearing / 45.0 + 0.5).astype(np.int64) % 8
    return np.where((vx == 0) & (vy == 0), 0, k + 1).astype(np.int8)


def in_sight_cone(facing, vx, vy):
    """Return whether vectors ``(vx, vy)`` lie within 67.5 degrees of ``facing`` (1..8).

    ``vx, vy`` are integer arrays of one shape; returns ``bool`` of that shape
    (False for ``(0, 0)``). Exact in integers: with ``u = f . v`` and ``w = f x v``
    the angle is at most 67.5 degrees when ``u > 0`` and ``|w| <= (1 + sqrt 2) u``,
    that is ``|w| <= u`` or ``(|w| - u)**2 <= 2 u**2``.
    """
    vx = np.asarray(vx, dtype=np.int64)
    vy = np.asarray(vy, dtype=np.int64)
    fx, fy = DX[facing], DY[facing]
    u = fx * vx + fy * vy
    w = np.abs(fx * vy - fy * vx)
    return (u > 0) & ((w <= u) | ((w - u) ** 2 <= 2 * u * u))


def _line_of_sight(grid, xs, ys, chunk=16384):
    n = len(xs)
    wall_x, wall_y = interior_walls(grid)
    ia, ib = np.triu_indices(n, 1)
    clear = np.empty(len(ia), dtype=bool)
    for start in range(0, len(ia), chunk):
        a, b = ia[start : start + chunk], ib[start : start + chunk]
        clear[start : start + chunk] = segments_clear(xs[a], ys[a], xs[b], ys[b], wall_x, wall_y)
    los = np.zeros((n, n), dtype=bool)
    los[ia, ib] = clear
    los[ib, ia] = clear
    return los


def _levels(step_to, allowed=None):
    # Breadth-first search from every cell at once: ``int16 [source, cell]``, the fewest
    # legal moves from the source to the cell through ``allowed[source]`` cells (all when
    # None; the source itself always), -1 where none. Moves are legal both ways, so these
    # are also the moves from the cell to the source.
    n = step_to.shape[0]
    dist = np.full((n, n), -1, dtype=np.int16)
    np.fill_diagonal(dist, 0)
    frontier = np.eye(n, dtype=bool)
    level = 0
    while frontier.any():
        level += 1
        reached = np.zeros((n, n), dtype=bool)
        for d in range(8):
            nb = step_to[:, d]
            ok = nb >= 0
            reached[:, ok] |= frontier[:, nb[ok]]
        frontier = reached & (dist < 0)
        if allowed is not None:
            frontier &= allowed
        dist[frontier] = level
    return dist


def _path_tables(step_to, n):
    path_len = _levels(step_to)
    next_step = np.zeros((n, n), dtype=np.int8)
    for d in range(8):  # ascending: the lowest direction of a shortest path wins
        nb = step_to[:, d]
        ok = nb >= 0
        better = np.zeros((n, n), dtype=bool)
        better[ok] = path_len[nb[ok]] == path_len[ok] - 1
        better &= (next_step == 0) & (path_len > 0)
        next_step[better] = d + 1
    return path_len, next_step


def _sneak_steps(sees, step_to, next_step):
    # For each facing, the searches from every bad cell through the cells it does not see;
    # returns (sneak_step, sneak_hidden): the step, and whether it begins a hidden path
    n = step_to.shape[0]
    cells = np.arange(n)
    sneak = np.zeros((n, 8, n), dtype=np.int8)
    hidden = np.zeros((n, 8, n), dtype=bool)
    for f in range(8):
        dist = _levels(step_to, ~sees[f])
        # the first step: the neighbour nearest the bad cell by such a path, the lowest
        # direction among equals; my own cell may be seen (the path is the rest of it)
        best = np.full((n, n), np.iinfo(np.int16).max, dtype=np.int16)
        step = np.zeros((n, n), dtype=np.int8)
        for d in range(8):
            nb = step_to[:, d]
            ok = nb >= 0
            value = np.full((n, n), -1, dtype=np.int16)
            value[:, ok] = dist[:, nb[ok]]
            better = (value >= 0) & (value < best)
            step[better] = d + 1
            best[better] = value[better]
        step[cells, cells] = 0
        none = step == 0
        hidden[:, f, :] = ~none
        step[none] = next_step.T[none]  # no hidden path: the step MOVE_TO would make
        sneak[:, f, :] = step
    return sneak, hidden


def _safe_cells(los, xs, ys):
    n = len(xs)
    safe = np.full((n, n), -1, dtype=np.int16)
    cells = np.arange(n)
    hidden = ~los
    for my in range(n):
        d2 = (xs - xs[my]) ** 2 + (ys - ys[my]) ** 2
        order = np.argsort(d2, kind="stable")  # index order breaks ties: smaller y, then x
        reachable = los[my, order] | (order == my)
        ok = hidden[:, order] & reachable[None, :] & (order[None, :] != cells[:, None])
        first = np.argmax(ok, axis=1)
        safe[my] = np.where(ok[cells, first], order[first], -1)
    return safe


def build_tables(game_map):
    """Compute every table of a validated :class:`Map`; return ``dict[str, ndarray]``.

    Shapes and dtypes (``n`` floor cells, directions ``d`` at index ``d - 1``):
    ``cell_xy int16 [n,2]``, ``cell_of int16 [21,21]``, ``room_of uint8 [n]``,
    ``los bool [n,n]``, ``sees bool [8,n,n]``, ``toward int8 [n,n]``,
    ``wall_dist int8 [n,8]``, ``ray_cell int16 [n,8,20]``, ``step_to int16 [n,8]``,
    ``path_len int16 [n,n]``, ``next_step int8 [n,n]``, ``safe_cell int16 [n,n]``,
    ``sneak_step int8 [n,8,n]``, ``sneak_hidden bool [n,8,n]``,
    ``hidden_start int32 [n+1]``, ``hidden_cells int16 [total]``. See :class:`Arena`.
    """
    grid = np.asarray(game_map.grid)
    ys, xs = np.nonzero(grid == FLOOR)  # row-major: y, then x
    xs, ys = xs.astype(np.int64), ys.astype(np.int64)
    n = len(xs)
    cell_of = np.full((SIZE, SIZE), -1, dtype=np.int16)
    cell_of[ys, xs] = np.arange(n)
    los = _line_of_sight(grid, xs, ys)
    vx = xs[None, :] - xs[:, None]  # [a, b]: vector from a to b
    vy = ys[None, :] - ys[:, None]
    sees = np.stack([los & in_sight_cone(f, vx, vy) for f in range(1, 9)])
    wall_dist = np.zeros((n, 8), dtype=np.int8)
    ray_cell = np.zeros((n, 8, RAY_STEPS), dtype=np.int16)
    step_to = np.full((n, 8), -1, dtype=np.int16)
    for c in range(n):
        x0, y0 = int(xs[c]), int(ys[c])
        for d in range(1, 9):
            if legal_step(grid, x0, y0, d):
                step_to[c, d - 1] = cell_of[y0 + DY[d], x0 + DX[d]]
            x, y, k = x0, y0, 0
            ray_cell[c, d - 1, 0] = c
            while grid[y + DY[d], x + DX[d]] == FLOOR:
                x, y, k = x + DX[d], y + DY[d], k + 1
                if k < RAY_STEPS:
                    ray_cell[c, d - 1, k] = cell_of[y, x]
            wall_dist[c, d - 1] = k
            ray_cell[c, d - 1, k + 1 :] = ray_cell[c, d - 1, min(k, RAY_STEPS - 1)]
    path_len, next_step = _path_tables(step_to, n)
    sneak_step, sneak_hidden = _sneak_steps(sees, step_to, next_step)
    hidden = ~los
    np.fill_diagonal(hidden, False)
    counts = hidden.sum(axis=1)
    tables = {
        "cell_xy": np.stack([xs, ys], axis=1),
        "cell_of": cell_of,
        "room_of": np.asarray(game_map.rooms)[ys, xs],
        "los": los,
        "sees": sees,
        "toward": direction_toward(vx, vy),
        "wall_dist": wall_dist,
        "ray_cell": ray_cell,
        "step_to": step_to,
        "path_len": path_len,
        "next_step": next_step,
        "safe_cell": _safe_cells(los, xs, ys),
        "sneak_step": sneak_step,
        "sneak_hidden": sneak_hidden,
        "hidden_start": np.concatenate([[0], np.cumsum(counts)]),
        "hidden_cells": np.nonzero(hidden)[1],
    }
    return {name: np.ascontiguousarray(tables[name], dtype=dt) for name, dt in TABLE_DTYPES.items()}


def tables_digest(tables):
    """Return the sha256 (``bytes``, 32) of the tables' names, dtypes, shapes and bytes."""
    digest = hashlib.sha256()
    for name in TABLE_DTYPES:
        array = np.ascontiguousarray(tables[name])
        digest.update(f"{name}:{array.dtype.str}:{array.shape};".encode())
        digest.update(array.tobytes())
    return digest.digest()


class Arena:
    """The look-up tables of one map (build it with :func:`get_arena`).

    ``map`` (:class:`Map`), ``n`` (floor cells), ``key`` (cache key, sha256 hex),
    ``origin`` (how this object got its tables: ``"built"``, ``"disk"`` or
    ``"memory"``, the last when another Map object of the same text had them).
    Read-only numpy tables, with ``n`` floor cells in row-major order and
    direction ``d`` (1..8) at index ``d - 1``:

    - ``cell_xy`` int16 [n,2] ``(x, y)``; ``cell_of`` int16 [21,21] ``[y, x]``, -1 on walls;
      ``room_of`` uint8 [n], 0 or 1..26 for ``A``..``Z``.
    - ``los`` bool [n,n]: line of sight (RULES 3); symmetric, False on the diagonal.
    - ``sees`` bool [8,n,n]: ``sees[f-1, a, b]``, ``a`` facing ``f`` sees ``b``.
    - ``toward`` int8 [n,n]: direction 1..8 from ``a`` towards ``b``, 0 when equal.
    - ``wall_dist`` int8 [n,8]: floor cells on the ray before the first wall.
    - ``ray_cell`` int16 [n,8,20]: cell after ``min(k, wall_dist)`` steps.
    - ``step_to`` int16 [n,8]: cell reached by a legal move on the map, else -1.
    - ``path_len`` int16 [n,n]: fewest legal moves; ``next_step`` int8 [n,n]: the
      lowest direction of a first step of a shortest path, 0 when ``a == b``.
    - ``safe_cell`` int16 [n,n] ``[my, enemy]``: PUSH SAFE POSITION's cell, or -1.
    - ``sneak_step`` int8 [n,8,n] ``[enemy, its facing - 1, my]``: the direction of
      SNEAK_UP's step (``docs/programs.md``): the lowest direction of a first step of a
      shortest path of legal moves to the enemy's cell whose cells, but mine and its,
      the enemy does not see; where there is none, ``next_step[my, enemy]``; 0 on it.
    - ``sneak_hidden`` bool [n,8,n], the same index: whether ``sneak_step`` is the first
      step of such a hidden path (I_CAN_SNEAK_UP, the ``typed-stealth`` set).
    - ``hidden_start`` int32 [n+1], ``hidden_cells`` int16 [total]: CSR lists of the
      cells ``c != b`` without line of sight to ``b``, in index order.
    """

    def __init__(self, game_map, tables, key, origin="built"):
        self.map = game_map
        self.key = key
        self.origin = origin
        for name in TABLE_DTYPES:
            array = tables[name]
            array.setflags(write=False)
            setattr(self, name, array)
        self.n = int(self.cell_xy.shape[0])

    def __repr__(self):
        return f"<Arena {self.map.name!r}: {self.n} floor cells, key {self.key[:12]}>"

    def cell(self, x, y):
        """Return the index (``int``) of floor cell ``(x, y)``; ValueError if it is not floor."""
        if not (0 <= x < SIZE and 0 <= y < SIZE) or self.cell_of[y, x] < 0:
            raise ValueError(f"({x}, {y}) is not a floor cell of map {self.map.name!r}")
        return int(self.cell_of[y, x])

    def xy(self, c):
        """Return the ``(x, y)`` coordinates (``tuple[int, int]``) of cell index ``c``."""
        return int(self.cell_xy[c, 0]), int(self.cell_xy[c, 1])

    def distance(self, a, b):
        """Return the Euclidean distance (``float``) between the centres of cells ``a``, ``b``."""
        dx = int(self.cell_xy[a, 0]) - int(self.cell_xy[b, 0])
        dy = int(self.cell_xy[a, 1]) - int(self.cell_xy[b, 1])
        return math.sqrt(dx * dx + dy * dy)

    def arrays(self):
        """Return every table by name (``dict[str, ndarray]``, read-only; see the class doc)."""
        return {name: getattr(self, name) for name in TABLE_DTYPES}


def cache_folder(cache_dir=None):
    """Return the cache folder (``Path``).

    ``cache_dir`` if given, else ``$SOLDIER_DEAP_CACHE`` if set and not empty,
    else ``$XDG_CACHE_HOME/soldier-deap``, else ``~/.cache/soldier-deap``.
    """
    if cache_dir is not None:
        return Path(cache_dir)
    if os.environ.get(CACHE_ENV):
        return Path(os.environ[CACHE_ENV])
    base = os.environ.get("XDG_CACHE_HOME") or os.path.join(os.path.expanduser("~"), ".cache")
    return Path(base) / "soldier-deap"


def cache_path(key, cache_dir=None):
    """Return the path (``Path``) of the cache file of tables ``key``."""
    return cache_folder(cache_dir) / f"arena-{key}.npz"


def _read_cache(path, game_map):
    """Return the verified tables stored at ``path``, or None (missing, damaged or stale)."""
    try:
        with np.load(path, allow_pickle=False) as data:
            if set(data.files) != set(TABLE_DTYPES) | set(_META):
                return None
            if int(data["_version"]) != TABLE_VERSION:
                return None
            if data["_map_text"].tobytes() != game_map.text.encode("utf-8"):
                return None
            tables = {name: np.array(data[name]) for name in TABLE_DTYPES}
            digest = data["_digest"].tobytes()
    except Exception:  # unreadable, truncated, not a zip, bad member: never trusted
        return None
    if digest != tables_digest(tables):
        return None
    if any(tables[name].dtype != dt for name, dt in TABLE_DTYPES.items()):
        return None
    return tables


def _write_cache(path, game_map, tables):
    folder = path.parent
    tmp = None
    try:
        folder.mkdir(parents=True, exist_ok=True)
        fd, tmp = tempfile.mkstemp(dir=folder, prefix=".arena-", suffix=".tmp")
        with os.fdopen(fd, "wb") as handle:
            np.savez_compressed(
                handle,
                _map_text=np.frombuffer(game_map.text.encode("utf-8"), dtype=np.uint8),
                _version=np.array(TABLE_VERSION, dtype=np.int64),
                _digest=np.frombuffer(tables_digest(tables), dtype=np.uint8),
                **tables,
            )
        os.replace(tmp, path)
        tmp = None
    except OSError as exc:
        if str(folder) not in _WARNED:
            _WARNED.add(str(folder))
            warnings.warn(
                f"soldier-deap: cannot write the table cache in {folder} ({exc}); "
                "tables are kept in memory only",
                RuntimeWarning,
                stacklevel=3,
            )
    finally:
        if tmp is not None:
            try:
                os.unlink(tmp)
            except OSError:
                pass


def get_arena(map_or_name=None, cache_dir=None):
    """Return the :class:`Arena` of a map: a :class:`Map`, a shipped name or a path.

    ``None`` means the default map. Tables come from the in-process cache, else
    from the verified disk cache file (see :func:`cache_path`), else they are
    built and written (atomically; a folder that cannot be written only gives one
    warning). A damaged or stale cache file is rebuilt and rewritten.
    """
    if map_or_name is None:
        map_or_name = DEFAULT_MAP
    game_map = load_map(map_or_name)
    key = table_key(game_map.text)
    memo = (key, game_map.name, game_map.source)
    if memo in _ARENAS:
        return _ARENAS[memo]
    tables, origin = _TABLES.get(key), "memory"
    if tables is None:
        checked = parse_map(game_map.text, game_map.name, game_map.source)  # a hand-made Map too
        if not (
            np.array_equal(checked.grid, game_map.grid)
            and np.array_equal(checked.rooms, game_map.rooms)
        ):
            raise ValueError(f"map {game_map.name!r}: grid or rooms do not match its text")
        path = cache_path(key, cache_dir)
        tables, origin = _read_cache(path, game_map), "disk"
        if tables is None:
            tables, origin = build_tables(game_map), "built"
            _write_cache(path, game_map, tables)
        _TABLES[key] = tables
    arena = Arena(game_map, tables, key, origin)
    _ARENAS[memo] = arena
    return arena


def clear_memory_cache():
    """Forget the tables held in this process (the disk cache is left alone)."""
    _TABLES.clear()
    _ARENAS.clear()
