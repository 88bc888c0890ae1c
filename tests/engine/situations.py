"""Hand-made battle situations for the reference engine's rule tests.

A situation is drawn as a small picture of the inside of a map: row ``i`` of
the picture is ``y = i + 1`` and column ``j`` is ``x = j + 1``; every cell
the picture does not cover is wall. ``#`` is wall and ``.`` floor, and a
lower-case letter is a floor cell with a name: ``g`` places the good soldier,
``b`` the bad one, any other letter is a mark the test can refer to.

The rule tests assert their preconditions about sight, so a test whose picture
does not show what it means fails loudly rather than passing by accident.
"""

import textwrap
from functools import cache

from deap import gp

from soldier_deap import codes
from soldier_deap.arena import load_map, parse_map
from soldier_deap.arena.tables import Arena, build_tables, table_key
from soldier_deap.engine.reference import Battle
from soldier_deap.programs.closures import ActionTaken
from soldier_deap.programs.parse import parse_program
from soldier_deap.programs.sets import get_pset
from soldier_deap.rules import DEFAULT_RULES, Rules

SIZE = codes.SIZE
NO_CELL = codes.NO_CELL
N, NE, E, SE, S, SW, W, NW = range(1, 9)

ALWAYS_HIT = Rules(hit_base=1.0, hit_floor=1.0, injured_factor=1.0, moving_factor=1.0)
NEVER_HIT = Rules(hit_base=0.0, hit_floor=0.0)
IDLE = "0.0"

# == Pictures shared by the rule tests ========================================

# The good soldier g (3,4) faces north towards the bad soldier b (3,2), two cells away.
FACING_PAIR = """
.....
..b..
.....
..g..
.#...
"""

# Neither soldier sees the other with good facing N; facing N, b sees no cell at all.
QUIET = """
.....b.
.g.....
.......
...#...
.......
"""

# g (2,3) and b (5,3) on one row, distance 3.
ROW = """
.......
.......
.g..b..
.......
...#...
"""

# g (4,3) in an open room.
OPEN = """
b......
.......
...g...
.......
.....#.
"""

# g (2,2), b (5,2) on its eastward ray; (3,3)->(4,4) squeezes between walls (4,3) and (3,4).
RAYS = """
.........
.g..b....
...#.....
..#......
.........
"""

# Seen from b (3,2), the cells (2,4) and (4,4) beside g (3,4) are hidden behind the walls.
SAFE_TIE_X = """
.....
..b..
.#.#.
..g..
.....
"""


def map_text(picture):
    """The 21 x 21 map text of ``picture`` and the ``(x, y)`` of its marks."""
    rows = [row for row in textwrap.dedent(picture).strip("\n").split("\n")]
    grid = [["#"] * SIZE for _ in range(SIZE)]
    marks = {}
    for y, row in enumerate(rows, start=1):
        for x, char in enumerate(row.strip(), start=1):
            if char.islower():
                if char in marks:
                    raise ValueError(f"mark {char!r} used twice")
                marks[char] = (x, y)
                char = "."
            grid[y][x] = char
    return "\n".join("".join(row) for row in grid) + "\n", marks


@cache
def _arena_of_text(text, name):
    game_map = parse_map(text, name=name) if name == "scene" else load_map(name)
    return Arena(game_map, build_tables(game_map), table_key(game_map.text))


def arena_of(picture):
    """The arena (tables built in memory, no disk cache) and the marks' cells."""
    text, marks = map_text(picture)
    arena = _arena_of_text(text, "scene")
    return arena, {k: arena.cell(x, y) for k, (x, y) in marks.items()}


def paper():
    """The arena of the shipped ``paper`` map, built in memory."""
    return _arena_of_text(None, "paper")


def line_of(main, adfs=(IDLE, IDLE, IDLE, IDLE)):
    """A whole program line: ``main`` itself if it is one, else RETURN of it."""
    if main.startswith("RETURN("):
        return main
    return f"RETURN({main}, {', '.join(adfs)})"


@cache
def compiled(main, pset="stack"):
    """The compiled program of ``main`` (a main tree or a whole line) in set ``pset``.

    Compiled programs hold no state, so they are shared.
    """
    ps = get_pset(pset)
    return gp.compile(parse_program(line_of(main), ps), ps)


def scene(
    picture,
    good=N,
    bad=N,
    main=IDLE,
    pset="stack",
    rules=DEFAULT_RULES,
    seed=0,
    index=0,
):
    """A battle on ``picture`` with the soldiers on ``g`` and ``b`` facing ``good``, ``bad``.

    The battle is made as usual (placement draws from its stream), then the
    soldiers are put by hand where the picture says. ``battle.marks`` maps
    each mark letter to its cell.
    """
    arena, marks = arena_of(picture)
    if "g" not in marks or "b" not in marks:
        raise ValueError("a scene's picture places both soldiers: marks 'g' and 'b'")
    battle = Battle([compiled(main, pset)], arena, rules, seed, index)
    battle.good.cell = marks["g"]
    battle.good.visited = {marks["g"]}
    battle.bad.cell = marks["b"]
    battle.good.facing = good
    battle.bad.facing = bad
    battle.marks = marks
    return battle


def use(battle, main, pset="stack"):
    """Give ``battle`` the program ``main`` for its next steps."""
    battle.programs = [compiled(main, pset)]


def evaluate(battle, main, pset="stack"):
    """Run ``main`` once on ``battle`` outside a step (no look at the start).

    Returns ``(value, action name)``: the value of the main tree and ``None``
    when no action was reached, else ``(None, the action's name)``.
    """
    try:
        return compiled(main, pset)(battle), None
    except ActionTaken as taken:
        return None, codes.ACTION_NAMES[taken.action]


def value(battle, main, pset="stack"):
    """The value of ``main`` run once on ``battle`` (it must reach no action)."""
    result, action = evaluate(battle, main, pset)
    assert action is None, f"{main} reached action {action}"
    return result


def typed_value(battle, number):
    """The value of the typed set's number expression ``number``, run once."""
    battle.good.registers[7] = float("nan")
    _, action = evaluate(battle, f"DO_TWO(0, STORE_IN_REGISTER(7, {number}), NOTHING)", "typed")
    assert action == "NOTHING"
    return battle.good.registers[7]


def xy(battle, cell):
    """The ``(x, y)`` of ``cell`` on the battle's arena."""
    return battle.arena.xy(cell)


def cell(battle, x, y):
    """The cell of ``(x, y)`` on the battle's arena."""
    return battle.arena.cell(x, y)


def hit_p(distance, shooter_injured=False, target_moving=False):
    """RULES 5's hit probability with the default factors, written out afresh."""
    p = max(0.1, 0.9 - 0.04 * distance)
    if shooter_injured:
        p *= 0.6
    if target_moving:
        p *= 0.6
    return p


def safe_by_hand(arena, me, enemy):
    """PUSH SAFE POSITION's cell (RULES 7) for ``me`` and ``enemy``, found by hand."""
    los = arena.los
    best = None
    for c in range(arena.n):
        if c == enemy or los[enemy, c] or not (c == me or los[me, c]):
            continue
        x, y = arena.xy(c)
        mx, my = arena.xy(me)
        key = ((x - mx) ** 2 + (y - my) ** 2, y, x)
        if best is None or key < best[0]:
            best = (key, c)
    return NO_CELL if best is None else best[1]


class ScriptedStream:
    """A stand-in for a battle's stream that hands out given numbers and counts draws."""

    def __init__(self, uniforms=(), belows=()):
        self.uniforms = list(uniforms)
        self.belows = list(belows)
        self.draws = 0
        self.calls = []

    def uniform(self):
        self.draws += 1
        self.calls.append("uniform")
        if not self.uniforms:
            raise AssertionError("an unexpected uniform draw")
        return self.uniforms.pop(0)

    def below(self, n):
        self.draws += 1
        self.calls.append(("below", n))
        if not self.belows:
            raise AssertionError(f"an unexpected below({n}) draw")
        return self.belows.pop(0)
