"""Map files: format, validation errors (RULES section 1) and the shipped maps."""

from pathlib import Path

import numpy as np
import pytest

from soldier_deap.arena import DEFAULT_MAP, Map, MapError, load_map, parse_map, shipped_maps
from soldier_deap.codes import FLOOR, SIZE, WALL

PAPER = """\
#####################
#AAAAAAA#BBBBBBBBBBB#
#AAAAAAA#BBBBBBBBBBB#
#AAAAAAA#BBBBBBBBBBB#
#AAAAAAA#BBBBBBBBBBB#
#AAAAAAA#BBBBBBBBBBB#
#AAAAAAA#BBBBBBBBBBB#
#AAAAAAAABBBBBBBBBBB#
#AAAAAAAABBBBBBBBBBB#
#AAAAAAAABBBBBBBBBBB#
#AAA#############BBB#
#CCCCCCCCCCCCDDDDDDD#
#CCCCCCCCCCCCDDDDDDD#
#CCCCCCCCCCCCDDDDDDD#
#CCCCCCCCCCC#DDDDDDD#
#CCCCCCCCCCC#DDDDDDD#
#CCCCCCCCCCC#DDDDDDD#
#CCCCCCCCCCC#DDDDDDD#
#CCCCCCCCCCC#DDDDDDD#
#CCCCCCCCCCC#DDDDDDD#
#####################
"""


def grid_text(walls=(), chars=None):
    """A 21x21 map text: outer walls, floor inside, extra walls and characters at (x, y)."""
    rows = [list("#" * SIZE)] + [list("#" + "." * (SIZE - 2) + "#") for _ in range(SIZE - 2)]
    rows.append(list("#" * SIZE))
    for x, y in walls:
        rows[y][x] = "#"
    for (x, y), char in (chars or {}).items():
        rows[y][x] = char
    return "\n".join("".join(row) for row in rows) + "\n"


PILLAR = grid_text(walls=[(10, 10)])


def error_of(text, **kw):
    with pytest.raises(MapError) as info:
        parse_map(text, **kw)
    return info.value


# --- the shipped maps -----------------------------------------------------------------


def test_shipped_names():
    names = shipped_maps()
    assert names == sorted(names)
    assert {"paper", "bunker", "corridors"} <= set(names)
    assert DEFAULT_MAP == "paper"


def test_paper_is_the_rules_map():
    m = load_map("paper")
    assert m.text == PAPER
    assert m.name == "paper"
    assert int(np.count_nonzero(m.grid == FLOOR)) == 336
    counts = {letter: int(np.count_nonzero(m.rooms == i + 1)) for i, letter in enumerate("ABCD")}
    assert counts == {"A": 69, "B": 102, "C": 102, "D": 63}
    assert m.room_letters == ("A", "B", "C", "D")
    assert not (m.rooms[m.grid == WALL]).any()


@pytest.mark.parametrize("name", shipped_maps())
def test_every_shipped_map_is_valid(name):
    m = load_map(name)
    lines = m.text.split("\n")
    assert len(lines) == SIZE + 1 and lines[-1] == ""
    assert all(len(line) == SIZE for line in lines[:-1])
    assert len(m.room_letters) >= 4, "a shipped map has several rooms"
    again = parse_map(m.text, name=name, source=m.source)  # validation passes again
    assert again == m


def test_map_arrays():
    m = parse_map(grid_text(walls=[(10, 10)], chars={(3, 4): "Q", (5, 6): "A"}))
    assert m.grid.dtype == np.uint8 and m.grid.shape == (SIZE, SIZE)
    assert m.rooms.dtype == np.uint8 and m.rooms.shape == (SIZE, SIZE)
    assert m.grid[10, 10] == WALL and m.grid[0, 0] == WALL and m.grid[10, 9] == FLOOR
    assert m.rooms[4, 3] == ord("Q") - ord("A") + 1 and m.rooms[6, 5] == 1
    assert np.count_nonzero(m.rooms) == 2
    assert m.room_letters == ("A", "Q")
    with pytest.raises(ValueError):
        m.grid[1, 1] = WALL
    with pytest.raises(ValueError):
        m.rooms[1, 1] = 3
    assert hash(m) == hash(parse_map(m.text))


def test_crlf_and_final_newline():
    base = parse_map(PILLAR)
    assert parse_map(PILLAR.replace("\n", "\r\n")).text == base.text
    assert parse_map(PILLAR.rstrip("\n")).text == base.text
    assert np.array_equal(parse_map(PILLAR.replace("\n", "\r\n")).grid, base.grid)


# --- errors of RULES section 1 --------------------------------------------------------


def test_unexpected_character_names_line_and_column():
    text = grid_text(walls=[(10, 10)], chars={(6, 2): "x"})
    err = error_of(text, source="maps/x.txt")
    assert (err.source, err.line, err.column) == ("maps/x.txt", 3, 7)
    assert str(err) == (
        "maps/x.txt:3:7: unexpected character 'x' (expected '#', '.' or a letter A-Z)"
    )
    assert isinstance(err, ValueError)


@pytest.mark.parametrize("char", ["a", " ", "\t", "0", "@", "\r"])
def test_other_characters(char):
    err = error_of(grid_text(walls=[(10, 10)], chars={(4, 7): char}))
    assert (err.line, err.column) == (8, 5)
    assert repr(char) in str(err)


def test_ragged_lines():
    lines = PILLAR.split("\n")
    short = lines.copy()
    short[4] = short[4][:-3]  # 18 characters
    err = error_of("\n".join(short))
    assert (err.line, err.column) == (5, 19)
    assert "ragged" in str(err) and "18" in str(err)
    long = lines.copy()
    long[6] = long[6] + "#"
    err = error_of("\n".join(long))
    assert (err.line, err.column) == (7, 22)


def test_wrong_number_of_lines():
    lines = PILLAR.rstrip("\n").split("\n")
    err = error_of("\n".join(lines[:-1]) + "\n")
    assert (err.line, err.column) == (21, None)
    assert "20" in str(err) and str(err).startswith("<string>:21: ")
    err = error_of("\n".join(lines + ["#" * SIZE]) + "\n")
    assert (err.line, err.column) == (22, None)
    err = error_of(PILLAR + "\n")  # a blank line after the map
    assert err.line == 22
    err = error_of("")
    assert err.line == 1


@pytest.mark.parametrize(
    "x, y, char", [(0, 5, "."), (20, 0, "A"), (7, 20, "."), (20, 13, "Z"), (0, 0, ".")]
)
def test_missing_outer_wall(x, y, char):
    err = error_of(grid_text(walls=[(10, 10)], chars={(x, y): char}))
    assert (err.line, err.column) == (y + 1, x + 1)
    assert "outer wall" in str(err)


def test_too_few_floor_cells():
    solid = [(x, y) for x in range(1, 20) for y in range(1, 20)]
    err = error_of(grid_text(walls=solid))
    assert err.line is None and err.column is None and "at least 2" in str(err)
    err = error_of(grid_text(walls=solid[1:]))
    assert err.line is None and "1 floor cell" in str(err)


def test_cut_off_floor():
    # A pocket at x=17..19, y=17..19 closed by a wall ring.
    ring = [(16, y) for y in range(16, 20)] + [(x, 16) for x in range(16, 20)]
    err = error_of(grid_text(walls=ring))
    assert (err.line, err.column) == (18, 18)  # cell (17, 17), the first one cut off
    assert "cannot be reached" in str(err) and "9 of" in str(err)


def test_diagonal_squeeze_cuts_off():
    # (1, 1) only touches the rest diagonally, between the walls (2, 1) and (1, 2).
    err = error_of(grid_text(walls=[(2, 1), (1, 2)]))
    assert (err.line, err.column) == (2, 2)
    # With one of the two walls gone, the cell is reachable again.
    parse_map(grid_text(walls=[(2, 1)]))


def test_no_hidden_pair():
    err = error_of(grid_text())
    assert err.line is None and "line of sight" in str(err)
    # A corner cell filled: segments only graze its corner, still no hidden pair.
    err = error_of(grid_text(walls=[(1, 1)]))
    assert err.line is None and "line of sight" in str(err)
    parse_map(grid_text(walls=[(2, 2)]))  # (1, 1) and (3, 3) are out of sight


# --- loading --------------------------------------------------------------------------


def test_load_from_path(tmp_path):
    path = tmp_path / "arena1.txt"
    path.write_bytes(PILLAR.replace("\n", "\r\n").encode())
    for arg in (path, str(path)):
        m = load_map(arg)
        assert isinstance(m, Map) and m.name == "arena1" and m.source == str(path)
        assert m.text == PILLAR
    bom = tmp_path / "bom.txt"
    bom.write_bytes(b"\xef\xbb\xbf" + PILLAR.encode())
    assert load_map(bom).text == PILLAR
    m = load_map("paper")
    assert load_map(m) is m


def test_load_errors(tmp_path):
    with pytest.raises(MapError) as info:
        load_map("no-such-map")
    for name in shipped_maps():
        assert name in str(info.value)
    with pytest.raises(FileNotFoundError) as info:
        load_map(tmp_path / "missing.txt")
    assert "paper" in str(info.value) and "bunker" in str(info.value)
    bad = tmp_path / "bad.txt"
    bad.write_text(grid_text(walls=[(10, 10)], chars={(2, 3): "?"}))
    with pytest.raises(MapError) as info:
        load_map(bad)
    assert str(info.value).startswith(f"{bad}:4:3: ")
    latin = tmp_path / "latin.txt"
    latin.write_bytes(b"\xe9" + PILLAR.encode())
    with pytest.raises(MapError):
        load_map(latin)


def test_shipped_files_are_package_data():
    folder = Path(__file__).resolve().parents[2] / "soldier_deap" / "arena" / "maps"
    assert sorted(p.stem for p in folder.glob("*.txt")) == shipped_maps()
    for name in shipped_maps():
        assert load_map(name).text == (folder / f"{name}.txt").read_text()
