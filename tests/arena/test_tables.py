"""Look-up tables (RULES sections 3, 5, 7) and their disk cache."""

import hashlib
import math
import random
import warnings
from collections import deque
from fractions import Fraction

import numpy as np
import pytest

from soldier_deap.arena import (
    CACHE_ENV,
    TABLE_VERSION,
    cache_folder,
    cache_path,
    clear_memory_cache,
    get_arena,
    load_map,
    parse_map,
    shipped_maps,
)
from soldier_deap.arena import tables as tables_module
from soldier_deap.arena.tables import TABLE_DTYPES, direction_toward, in_sight_cone
from soldier_deap.codes import DX, DY, FLOOR, SIZE, WALL, turn


def grid_text(walls=()):
    rows = [list("#" * SIZE)] + [list("#" + "." * (SIZE - 2) + "#") for _ in range(SIZE - 2)]
    rows.append(list("#" * SIZE))
    for x, y in walls:
        rows[y][x] = "#"
    return "\n".join("".join(row) for row in rows) + "\n"


@pytest.fixture(scope="module")
def cache(tmp_path_factory):
    return tmp_path_factory.mktemp("arena-cache")


@pytest.fixture(scope="module", params=shipped_maps())
def arena(request, cache):
    return get_arena(request.param, cache_dir=cache)


def hand(walls, cache):
    return get_arena(parse_map(grid_text(walls), name="hand"), cache_dir=cache)


def exact_blocked(a, b, wall):
    """Independent exact test: does segment a-b enter the open unit square around wall?"""
    lo, hi = Fraction(0), Fraction(1)
    for p, q, w in ((a[0], b[0], wall[0]), (a[1], b[1], wall[1])):
        d = q - p
        if d == 0:
            if abs(p - w) * 2 >= 1:
                return False
            continue
        t1, t2 = Fraction(2 * (w - p) - 1, 2 * d), Fraction(2 * (w - p) + 1, 2 * d)
        lo, hi = max(lo, min(t1, t2)), min(hi, max(t1, t2))
    # open intervals in t intersected with the closed [0, 1]
    return lo < hi


def exact_los(grid, a, b, interior=False):
    walls = zip(*np.nonzero(grid == WALL), strict=True)
    walls = [(x, y) for y, x in walls if not interior or (0 < x < SIZE - 1 and 0 < y < SIZE - 1)]
    return not any(exact_blocked(a, b, w) for w in walls)


# --- layout ---------------------------------------------------------------------------


def test_shapes_dtypes_readonly(arena):
    n = arena.n
    shapes = {
        "cell_xy": (n, 2), "cell_of": (SIZE, SIZE), "room_of": (n,), "los": (n, n),
        "sees": (8, n, n), "toward": (n, n), "wall_dist": (n, 8), "ray_cell": (n, 8, 20),
        "step_to": (n, 8), "path_len": (n, n), "next_step": (n, n), "safe_cell": (n, n),
        "hidden_start": (n + 1,),
    }  # fmt: skip
    arrays = arena.arrays()
    assert list(arrays) == list(TABLE_DTYPES)
    for name, array in arrays.items():
        assert array.dtype == TABLE_DTYPES[name], name
        if name in shapes:
            assert array.shape == shapes[name], name
        assert not array.flags.writeable, name
        assert array is getattr(arena, name)
    assert arena.hidden_cells.shape == (arena.hidden_start[-1],)
    assert n == int(np.count_nonzero(arena.map.grid == FLOOR))


def test_cells_row_major(arena):
    xy = arena.cell_xy.astype(int)
    assert np.all(np.diff(xy[:, 1] * SIZE + xy[:, 0]) > 0)
    for c in range(arena.n):
        x, y = arena.xy(c)
        assert arena.cell(x, y) == c and arena.cell_of[y, x] == c
        assert arena.room_of[c] == arena.map.rooms[y, x]
    assert np.all(arena.cell_of[arena.map.grid == WALL] == -1)
    for x, y in [(0, 0), (-1, 3), (21, 5)]:
        with pytest.raises(ValueError, match=rf"\({x}, {y}\)"):
            arena.cell(x, y)


def test_key_and_distance(arena):
    expected = f"{arena.map.text}soldier-deap arena tables version {TABLE_VERSION}\n"
    assert arena.key == hashlib.sha256(expected.encode()).hexdigest()
    a, b = arena.cell(1, 1), arena.cell(4, 5)
    assert arena.distance(a, b) == 5.0 and arena.distance(b, a) == 5.0
    assert arena.distance(a, a) == 0.0


# --- line of sight and sight cones ----------------------------------------------------


def test_los_hand_cases(cache):
    pillar = hand([(10, 10)], cache)
    c = pillar.cell
    assert not pillar.los[c(9, 10), c(11, 10)]
    assert not pillar.los[c(10, 5), c(10, 15)]
    assert pillar.los[c(9, 9), c(11, 9)]
    assert not pillar.los[c(9, 9), c(11, 11)]  # through the centre
    assert pillar.los[c(9, 10), c(10, 11)]  # grazes the corner (9.5, 10.5)
    # The segment (1,1)-(4,2) passes through the corner (2.5, 1.5) only of (3,1), (2,2).
    graze = hand([(3, 1), (2, 2)], cache)
    assert graze.los[graze.cell(1, 1), graze.cell(4, 2)]
    block = hand([(2, 1), (2, 2)], cache)  # it does cross (2, 1)
    assert not block.los[block.cell(1, 1), block.cell(4, 2)]
    # A diagonal squeeze: sight passes between two walls that meet at a corner.
    squeeze = hand([(5, 4), (4, 5)], cache)
    assert squeeze.los[squeeze.cell(4, 4), squeeze.cell(5, 5)]
    assert squeeze.los[squeeze.cell(3, 3), squeeze.cell(7, 7)]


def test_los_symmetric_never_self(arena):
    assert np.array_equal(arena.los, arena.los.T)
    assert not arena.los.diagonal().any()
    assert arena.los.any() and (~arena.los).any()


def test_los_matches_exact_fractions(arena):
    rng = random.Random(7)
    grid = arena.map.grid
    for _ in range(600):
        a, b = rng.randrange(arena.n), rng.randrange(arena.n)
        if a != b:
            assert arena.los[a, b] == exact_los(grid, arena.xy(a), arena.xy(b)), (a, b)


def test_los_all_pairs_hand_map(cache):
    walls = [(5, 4), (4, 5), (9, 9), (10, 9), (13, 3), (3, 14), (15, 15), (16, 14)]
    small = hand(walls, cache)
    cells = [c for c in range(small.n) if max(abs(v - 9) for v in small.xy(c)) <= 5]
    grid = small.map.grid
    for i, a in enumerate(cells):
        for b in cells[i + 1 :]:
            expected = exact_los(grid, small.xy(a), small.xy(b), interior=True)
            assert small.los[a, b] == expected, (small.xy(a), small.xy(b))


def float_angle(facing, vx, vy):
    fx, fy = DX[facing], DY[facing]
    cos = (fx * vx + fy * vy) / (math.hypot(fx, fy) * math.hypot(vx, vy))
    return math.degrees(math.acos(max(-1.0, min(1.0, cos))))


def test_sight_cone_against_float_angles(arena):
    xy = arena.cell_xy.astype(int)
    closest = 90.0
    for f in range(1, 9):
        for a in range(0, arena.n, 3):
            for b in range(arena.n):
                if a == b:
                    assert not arena.sees[f - 1, a, b]
                    continue
                angle = float_angle(f, xy[b, 0] - xy[a, 0], xy[b, 1] - xy[a, 1])
                closest = min(closest, abs(angle - 67.5))
                assert arena.sees[f - 1, a, b] == (arena.los[a, b] and angle <= 67.5)
    assert closest > 1e-6  # no pair is a rounding question


def test_each_pair_seen_from_three_facings(arena):
    assert np.array_equal(arena.sees.sum(axis=0), 3 * arena.los.astype(int))
    assert not (arena.sees & ~arena.los[None]).any()


def test_cone_boundary():
    # tan 67.5 = 2.41421...: 70/29 = 2.41379 is inside, 99/41 = 2.41463 outside.
    assert in_sight_cone(1, 70, -29) and in_sight_cone(1, -70, -29)
    assert not in_sight_cone(1, 99, -41) and not in_sight_cone(1, -99, -41)
    assert in_sight_cone(3, 29, 70) and not in_sight_cone(3, 41, 99)
    # Facing NE: rotate (70, -29) by 45 degrees clockwise, scaled by sqrt 2: (99, 41).
    assert in_sight_cone(2, 99, 41) and not in_sight_cone(2, 140, 58)
    assert in_sight_cone(1, 1, -1) and in_sight_cone(1, 2, -1)  # 45, 63.4 degrees
    assert not in_sight_cone(1, 1, 0) and not in_sight_cone(1, 0, 1)  # 90, 180
    assert not in_sight_cone(1, 0, 0)
    assert float_angle(1, 70, -29) < 67.5 < float_angle(1, 99, -41)


# --- directions -----------------------------------------------------------------------


def test_toward_compass_and_bearings(cache):
    pillar = hand([(10, 10)], cache)
    c = pillar.cell
    for d in range(1, 9):
        assert pillar.toward[c(5, 5), c(5 + 3 * DX[d], 5 + 3 * DY[d])] == d
        assert direction_toward(DX[d], DY[d]) == d
    assert pillar.toward[c(5, 5), c(5, 5)] == 0
    cases = {(1, -2): 2, (1, -3): 1, (-2, 1): 6, (3, 1): 3, (2, 1): 4, (-1, -3): 1, (-2, -3): 8}
    for (vx, vy), d in cases.items():
        assert pillar.toward[c(8, 8), c(8 + vx, 8 + vy)] == d, (vx, vy)
    assert direction_toward(0, 0) == 0


def test_toward_nearest_and_opposite(arena):
    xy = arena.cell_xy.astype(float)
    for a in range(0, arena.n, 5):
        for b in range(arena.n):
            if a == b:
                continue
            v = xy[b] - xy[a]
            scores = [np.dot(v, (DX[d], DY[d])) / math.hypot(DX[d], DY[d]) for d in range(1, 9)]
            assert arena.toward[a, b] == int(np.argmax(scores)) + 1
            assert arena.toward[b, a] == turn(int(arena.toward[a, b]), 4)


def test_wall_dist_and_ray_cell_hand(cache):
    walls = [(5, 1), (5, 4), (4, 5), (1, 9)]
    arena = hand(walls, cache)
    c = arena.cell
    start = c(1, 1)
    assert list(arena.wall_dist[start]) == [0, 0, 3, 18, 7, 0, 0, 0]
    east = arena.ray_cell[start, 2]
    assert list(east) == [start, c(2, 1), c(3, 1)] + [c(4, 1)] * 17
    south = arena.ray_cell[start, 4]
    assert list(south[:8]) == [c(1, y) for y in range(1, 9)]
    assert set(south[8:]) == {c(1, 8)}
    se = arena.ray_cell[start, 3]  # passes the squeeze between (5, 4) and (4, 5)
    assert list(se[:19]) == [c(k, k) for k in range(1, 20)] and se[19] == c(19, 19)
    assert list(arena.ray_cell[start, 0]) == [start] * 20


def test_rays_end_before_a_wall(arena):
    xy = arena.cell_xy.astype(int)
    grid = arena.map.grid
    for cell in range(arena.n):
        for d in range(1, 9):
            wd = int(arena.wall_dist[cell, d - 1])
            for k in range(20):
                step = min(k, wd)
                x, y = xy[cell, 0] + step * DX[d], xy[cell, 1] + step * DY[d]
                assert arena.ray_cell[cell, d - 1, k] == arena.cell_of[y, x]
            x, y = xy[cell, 0] + (wd + 1) * DX[d], xy[cell, 1] + (wd + 1) * DY[d]
            assert grid[y, x] == WALL


# --- moves and paths ------------------------------------------------------------------


def test_step_to_squeeze(cache):
    two = hand([(5, 4), (4, 5)], cache)
    assert two.step_to[two.cell(4, 4), 3] == -1  # SE between two walls
    assert two.step_to[two.cell(5, 5), 7] == -1  # and back NW
    assert two.step_to[two.cell(5, 3), 5] == two.cell(4, 4)  # SW: (4,3) floor, (5,4) wall
    one = hand([(5, 4), (10, 10)], cache)
    assert one.step_to[one.cell(4, 4), 3] == one.cell(5, 5)
    assert one.step_to[one.cell(4, 4), 2] == -1  # E into the wall
    assert one.step_to[one.cell(1, 1), 0] == -1 and one.step_to[one.cell(1, 1), 7] == -1


def test_step_to_symmetric(arena):
    xy = arena.cell_xy.astype(int)
    for a in range(arena.n):
        for d in range(1, 9):
            b = int(arena.step_to[a, d - 1])
            if b >= 0:
                assert tuple(xy[b] - xy[a]) == (DX[d], DY[d])
                assert arena.step_to[b, turn(d, 4) - 1] == a


def bfs(arena, source):
    dist = {source: 0}
    queue = deque([source])
    while queue:
        a = queue.popleft()
        for b in arena.step_to[a]:
            if b >= 0 and int(b) not in dist:
                dist[int(b)] = dist[a] + 1
                queue.append(int(b))
    return dist


def test_path_len(arena):
    assert np.array_equal(arena.path_len, arena.path_len.T)
    assert (arena.path_len >= 0).all() and not arena.path_len.diagonal().any()
    for source in range(0, arena.n, 37):
        dist = bfs(arena, source)
        assert [dist[b] for b in range(arena.n)] == list(arena.path_len[source])


def test_next_step_follows_shortest_lowest(arena):
    rng = random.Random(3)
    assert not arena.next_step.diagonal().any()
    for _ in range(400):
        a, b = rng.randrange(arena.n), rng.randrange(arena.n)
        length, here = int(arena.path_len[a, b]), a
        for _ in range(length):
            d = int(arena.next_step[here, b])
            for lower in range(1, d):  # no lower direction starts a shortest path
                nb = int(arena.step_to[here, lower - 1])
                assert nb < 0 or arena.path_len[nb, b] != arena.path_len[here, b] - 1
            here = int(arena.step_to[here, d - 1])
            assert here >= 0
        assert here == b


def test_next_step_hand(cache):
    arena = hand([(10, 10)], cache)
    c = arena.cell
    assert arena.next_step[c(5, 5), c(7, 5)] == 2  # NE, E, SE all shortest: NE
    assert arena.next_step[c(5, 5), c(5, 8)] == 4  # SE, S, SW: SE
    assert arena.next_step[c(5, 5), c(2, 2)] == 8  # only NW
    assert arena.next_step[c(10, 9), c(10, 11)] == 4  # round the pillar: SE before SW
    assert arena.path_len[c(10, 9), c(10, 11)] == 2


# --- safe cells and hidden lists ------------------------------------------------------


def brute_safe(arena, my, enemy):
    best = None
    for c in range(arena.n):
        if (c == my or arena.los[my, c]) and c != enemy and not arena.los[enemy, c]:
            x, y = arena.xy(c)
            mx, my_ = arena.xy(my)
            key = ((x - mx) ** 2 + (y - my_) ** 2, y, x)
            if best is None or key < best[0]:
                best = (key, c)
    return -1 if best is None else best[1]


def test_safe_cell_hand(cache):
    pillar = hand([(10, 10)], cache)
    c = pillar.cell
    assert pillar.safe_cell[c(10, 13), c(10, 8)] == c(10, 13)  # already hidden: stay
    assert pillar.safe_cell[c(12, 12), c(10, 8)] == c(11, 12)
    # Ties at distance sqrt 2, same y: the smaller x wins.
    gap = hand([(9, 10), (11, 10)], cache)
    assert gap.los[gap.cell(10, 13), gap.cell(10, 8)]
    assert gap.safe_cell[gap.cell(10, 13), gap.cell(10, 8)] == gap.cell(9, 12)
    # The same turned a quarter: same x, the smaller y wins.
    side = hand([(10, 9), (10, 11)], cache)
    assert side.safe_cell[side.cell(13, 10), side.cell(8, 10)] == side.cell(12, 9)
    assert (pillar.safe_cell.diagonal() == -1).all()  # standing on the enemy's cell


def test_safe_cell_brute_force(arena):
    rng = random.Random(11)
    for _ in range(300):
        my, enemy = rng.randrange(arena.n), rng.randrange(arena.n)
        assert arena.safe_cell[my, enemy] == brute_safe(arena, my, enemy), (my, enemy)


def brute_hidden_dist(arena, enemy, facing):
    """Moves to ``enemy`` through cells it does not see, by relaxation to a fixed point."""
    hidden = [c == enemy or not arena.sees[facing - 1, enemy, c] for c in range(arena.n)]
    dist = {enemy: 0}
    changed = True
    while changed:
        changed = False
        for c in range(arena.n):
            if not hidden[c]:
                continue
            for d in range(8):
                nb = int(arena.step_to[c, d])
                if nb in dist and dist[nb] + 1 < dist.get(c, arena.n + 1):
                    dist[c] = dist[nb] + 1
                    changed = True
    return dist


def brute_sneak(arena, dist, enemy, my):
    """SNEAK_UP's direction from ``my`` given :func:`brute_hidden_dist`'s ``dist``, or None."""
    if my == enemy:
        return 0
    options = [(dist[nb], d + 1) for d in range(8)
               if (nb := int(arena.step_to[my, d])) >= 0 and nb in dist]  # fmt: skip
    return min(options)[1] if options else None


def test_sneak_step_brute_force(arena):
    rng = random.Random(17)
    walked = 0
    for _ in range(40):
        enemy, facing = rng.randrange(arena.n), rng.randrange(1, 9)
        dist = brute_hidden_dist(arena, enemy, facing)
        for my in rng.sample(range(arena.n), 5) + [enemy]:
            direction = brute_sneak(arena, dist, enemy, my)
            expected = int(arena.next_step[my, enemy]) if direction is None else direction
            assert arena.sneak_step[enemy, facing - 1, my] == expected, (enemy, facing, my)
            # I_CAN_SNEAK_UP's table: the step begins a hidden path (never on the enemy)
            hidden_way = direction is not None and my != enemy
            assert arena.sneak_hidden[enemy, facing - 1, my] == hidden_way, (enemy, facing, my)
            if direction is None or my == enemy:
                continue
            # with a hidden way in, the steps follow it to the enemy, unseen, one move nearer
            # at a time
            here, path = my, []
            while here != enemy:
                here = int(arena.step_to[here, arena.sneak_step[enemy, facing - 1, here] - 1])
                path.append(here)
            assert len(path) == min(dist[int(arena.step_to[my, d])] for d in range(8)
                                    if int(arena.step_to[my, d]) in dist) + 1  # fmt: skip
            assert not any(arena.sees[facing - 1, enemy, c] for c in path[:-1])
            walked += 1
    assert walked > 50


def test_hidden_lists(arena):
    start, cells = arena.hidden_start, arena.hidden_cells
    assert start[0] == 0 and start[-1] == len(cells) and (np.diff(start) >= 0).all()
    for b in range(arena.n):
        got = list(cells[start[b] : start[b + 1]])
        assert got == [c for c in range(arena.n) if c != b and not arena.los[b, c]]


# --- the cache ------------------------------------------------------------------------


@pytest.fixture
def fresh():
    clear_memory_cache()
    yield
    clear_memory_cache()


def test_cache_round_trip(tmp_path, fresh, monkeypatch):
    first = get_arena("paper", cache_dir=tmp_path)
    assert first.origin == "built"
    path = cache_path(first.key, tmp_path)
    assert path.is_file() and first.key in path.name
    assert [p.name for p in tmp_path.iterdir()] == [path.name]  # no temp file left
    assert get_arena("paper", cache_dir=tmp_path) is first  # in-process cache
    clear_memory_cache()

    def no_build(_map):
        raise AssertionError("tables were rebuilt")

    monkeypatch.setattr(tables_module, "build_tables", no_build)
    second = get_arena("paper", cache_dir=tmp_path)
    assert second.origin == "disk" and second is not first
    for name, array in first.arrays().items():
        assert np.array_equal(array, getattr(second, name)), name
        assert not getattr(second, name).flags.writeable


def damage_and_reload(tmp_path, damage):
    arena = get_arena("bunker", cache_dir=tmp_path)
    path = cache_path(arena.key, tmp_path)
    good = path.read_bytes()
    damage(path, good)
    clear_memory_cache()
    again = get_arena("bunker", cache_dir=tmp_path)
    assert again.origin == "built"
    assert np.array_equal(again.safe_cell, arena.safe_cell)
    clear_memory_cache()
    assert get_arena("bunker", cache_dir=tmp_path).origin == "disk"  # rewritten, good again


def flip(path, good):
    data = bytearray(good)
    for i in range(len(data) // 3, len(data) // 3 + 64):
        data[i] ^= 0xFF
    path.write_bytes(bytes(data))


@pytest.mark.parametrize(
    "damage",
    [
        flip,
        lambda path, good: path.write_bytes(good[: len(good) // 2]),
        lambda path, good: path.write_bytes(b""),
        lambda path, good: path.write_bytes(b"not a zip file at all"),
    ],
    ids=["flipped", "truncated", "empty", "garbage"],
)
def test_damaged_cache_is_rebuilt(tmp_path, fresh, damage):
    damage_and_reload(tmp_path, damage)


def rewrite(path, **changes):
    with np.load(path) as data:
        content = {name: data[name] for name in data.files}
    content.update(changes)
    np.savez(path, **content)


def test_wrong_digest_is_rebuilt(tmp_path, fresh):
    def tamper(path, good):
        with np.load(path) as data:
            los = ~data["los"]
        rewrite(path, los=los)  # a well-formed file whose arrays do not match the digest

    damage_and_reload(tmp_path, tamper)


def test_stale_cache_is_rebuilt(tmp_path, fresh):
    damage_and_reload(
        tmp_path, lambda path, good: rewrite(path, _version=np.array(TABLE_VERSION + 1))
    )
    other = load_map("paper").text.encode()
    damage_and_reload(
        tmp_path, lambda path, good: rewrite(path, _map_text=np.frombuffer(other, np.uint8))
    )


def test_cache_folder_choice(tmp_path, fresh, monkeypatch):
    monkeypatch.setenv(CACHE_ENV, str(tmp_path / "env"))
    monkeypatch.setenv("XDG_CACHE_HOME", str(tmp_path / "xdg"))
    assert cache_folder() == tmp_path / "env"
    arena = get_arena("corridors")
    assert cache_path(arena.key, tmp_path / "env").is_file()
    assert cache_folder(tmp_path / "arg") == tmp_path / "arg"
    monkeypatch.delenv(CACHE_ENV)
    assert cache_folder() == tmp_path / "xdg" / "soldier-deap"
    monkeypatch.delenv("XDG_CACHE_HOME")
    monkeypatch.setenv("HOME", str(tmp_path / "home"))
    assert cache_folder() == tmp_path / "home" / ".cache" / "soldier-deap"


def test_unwritable_cache_warns_once(tmp_path, fresh):
    blocker = tmp_path / "a-file"
    blocker.write_text("not a folder")
    with pytest.warns(RuntimeWarning, match="cannot write"):
        arena = get_arena("paper", cache_dir=blocker)
    assert arena.origin == "built" and arena.n == 336
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert get_arena("bunker", cache_dir=blocker).origin == "built"


def test_map_object_and_path(tmp_path, fresh):
    text = grid_text([(10, 10)])
    file = tmp_path / "pillar.txt"
    file.write_text(text)
    by_path = get_arena(file, cache_dir=tmp_path)
    by_map = get_arena(parse_map(text, name="other"), cache_dir=tmp_path)
    assert by_path.key == by_map.key and by_map.origin == "memory"
    assert by_path.map.name == "pillar" and by_map.map.name == "other"
    assert by_map.los is by_path.los
