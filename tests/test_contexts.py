"""Contexts (RULES section 9): measurement spaces, the nearest point, stages, rooms.

Selectors are checked at the moment the rules name: the start of the good
soldier's run in a step (after its first look), inside real steps of the
reference engine.
"""

import numpy as np
import pytest

from soldier_deap import codes
from soldier_deap.contexts import (
    BOOLEAN_DIMENSIONS,
    GENERIC_DIMENSIONS,
    STAGES,
    XY_DIMENSIONS,
    NearestPoint,
    RoomSelector,
    StageSelector,
    measure,
    nearest,
    space_bounds,
    space_scales,
)
from soldier_deap.engine.reference import Battle
from soldier_deap.rules import DEFAULT_RULES, Rules

from .engine.situations import E, N, S, arena_of, cell, compiled, paper, scene

# g (3,4) faces north towards b (3,2); the wall (6,5) is out of the way.
PAIR = """
.......
..b....
.......
..g....
.....#.
"""


class Recorder:
    """A selector that records the measurement it is called with, and picks gene 0."""

    def __init__(self, space):
        self.space = space
        self.seen = []

    def __call__(self, battle):
        self.seen.append(dict(zip(self.dimensions, measure(battle, self.space), strict=True)))
        return 0

    @property
    def dimensions(self):
        return XY_DIMENSIONS if self.space == "xy" else GENERIC_DIMENSIONS


def genes_storing_their_index(count):
    """Programs of which gene ``k`` stores ``k`` in R3 and does nothing."""
    return [compiled(f"STORE_IN_REGISTER(3, {k}.0)") for k in range(count)]


def measured_in_a_step(b, space):
    recorder = Recorder(space)
    b.selector = recorder
    b.step()
    assert len(recorder.seen) == 1
    return recorder.seen[0]


# == Measurements =============================================================


def test_the_xy_measurement_is_my_x_and_y():
    b = scene(PAIR)
    assert measured_in_a_step(b, "xy") == {"x": 3.0, "y": 4.0}


def test_the_generic_measurement_reads_the_good_soldiers_state_after_its_first_look():
    b = scene(PAIR, good=N, bad=S)
    b.good.health = codes.INJURED
    b.good.hurt_it = True
    b.good.ihb = [cell(b, 1, 1), cell(b, 2, 1)]
    b.good.iwg = [cell(b, 7, 1)]
    b.t = 9
    b.good.heard_step = 7
    assert not b.good.seen  # it will see the enemy when it looks at the start of the run
    m = measured_in_a_step(b, "generic")
    walls = {f"wall_{r}": float(v) for r, v in enumerate([3, 3, 4, 1, 1, 1, 2, 2])}
    assert m == {
        "x": 3.0,
        "y": 4.0,
        "facing": float(N),
        "hurt": 1.0,
        "sees": 1.0,
        "has_seen": 1.0,
        "has_hurt": 1.0,
        "see_each_other": 1.0,
        "heard_recently": 1.0,
        "enemy_distance": 2.0,
        **walls,
        "ihb_size": 2.0,
        "iwg_size": 1.0,
    }


def test_the_generic_measurement_of_a_soldier_that_knows_nothing():
    b = scene(PAIR, good=S, bad=S)  # the enemy sees it; it does not see the enemy
    assert b.bad_sees() and not b.good_sees()
    m = measured_in_a_step(b, "generic")
    for name in BOOLEAN_DIMENSIONS | {"enemy_distance", "ihb_size", "iwg_size"}:
        assert m[name] == 0.0, name
    assert m["facing"] == float(S)


@pytest.mark.parametrize("ago, recent", [(1, 1.0), (5, 1.0), (6, 0.0), (None, 0.0)])
def test_heard_recently_means_a_shot_heard_in_the_last_5_steps(ago, recent):
    b = scene(PAIR, good=S, bad=N)
    b.t = 19  # the step played is 20
    b.good.heard_step = None if ago is None else 20 - ago
    assert measured_in_a_step(b, "generic")["heard_recently"] == recent


def test_a_shot_heard_in_a_step_counts_from_the_next_step():
    b = scene(PAIR, good=S, bad=S, main="0.0", rules=Rules(hit_base=0.0, hit_floor=0.0))
    assert measured_in_a_step(b, "generic")["heard_recently"] == 0.0  # it shoots after deciding
    assert b.good.heard_step == 1
    assert measured_in_a_step(b, "generic")["heard_recently"] == 1.0


@pytest.mark.parametrize("space", ["xy", "generic"])
def test_every_dimension_is_scaled_to_weigh_alike_and_booleans_are_0_or_1(space):
    low, high = space_bounds(space, DEFAULT_RULES)
    scales = space_scales(space, DEFAULT_RULES)
    assert np.allclose(scales * (high - low), 1.0)
    arena = paper()
    walker = (
        "IFGTZ(TURN_LEFT, SHOOT, DO_THREE(0, PUSH_MY_POSITION, PUSH_TARGET_POSITION(1, 19),"
        " IFGTZ(DISTANCE_IN_DIRECTION(0), MOVE_FORWARD, TURN_RIGHT)))"
    )
    recorder = Recorder(space)
    for index in range(10):
        Battle([compiled(walker)], arena, seed=5, index=index, selector=recorder).play()
    values = np.array([list(m.values()) for m in recorder.seen])
    assert len(values) > 100
    assert (values >= low).all() and (values <= high).all()
    for d, name in enumerate(recorder.dimensions):
        if name in BOOLEAN_DIMENSIONS:
            assert set(values[:, d]) <= {0.0, 1.0}, name


def test_stack_sizes_scale_with_the_rules_stack_size():
    names = list(GENERIC_DIMENSIONS)
    scales = space_scales("generic", Rules(stack_size=4))
    assert scales[names.index("ihb_size")] == scales[names.index("iwg_size")] == 0.25


# == The nearest point ==========================================================


def test_nearest_point_distance_is_the_sum_of_scaled_absolute_differences():
    # by Euclid B = (2, 2.5) would be nearer (2.69 < 3); by the sum of differences A is (3 < 3.5)
    assert nearest(np.array([[0.0, 0.0], [2.0, 2.5]]), np.array([1.0, 1.0]), [3.0, 0.0]) == 0
    points = np.array([[0.0, 0.0], [3.0, 5.0]])
    assert nearest(points, np.array([1.0, 1.0]), [3.0, 0.0]) == 0  # 3 < 5
    assert nearest(points, np.array([1.0, 0.1]), [3.0, 0.0]) == 1  # 3 > 0.5


def test_nearest_point_ties_go_to_the_gene_listed_first():
    ones = np.ones(2)
    assert nearest(np.array([[0.0, 0.0], [10.0, 0.0]]), ones, [5.0, 0.0]) == 0
    assert nearest(np.array([[10.0, 0.0], [0.0, 0.0]]), ones, [5.0, 0.0]) == 0
    assert nearest(np.array([[9.0, 9.0], [1.0, 1.0], [1.0, 1.0]]), ones, [1.0, 1.0]) == 1
    assert nearest(np.array([[4.0, 4.0], [4.0, 4.0]]), ones, [0.0, 0.0]) == 0


def test_nearest_point_selector_runs_the_gene_of_the_nearest_point():
    arena, marks = arena_of(PAIR)
    points = np.array([[7.0, 1.0], [3.0, 4.0], [3.0, 4.0]])
    selector = NearestPoint("xy", points, space_scales("xy", DEFAULT_RULES))
    b = Battle(genes_storing_their_index(3), arena, selector=selector)
    b.good.cell, b.bad.cell, b.bad.facing = marks["g"], marks["b"], N
    b.step()
    assert b.gene == 1 and b.good.registers[3] == 1.0  # on gene 1's point (and gene 2's)
    b.good.cell = arena.cell(6, 1)
    b.step()
    assert b.gene == 0 and b.good.registers[3] == 0.0


# == The stage contexts ===========================================================


@pytest.mark.parametrize(
    "good, bad, seen, ago, stage",
    [
        (N, S, True, 1, "normal"),  # we see each other, whatever else holds
        (N, N, True, 1, "favourable"),  # I see it, it does not see me
        (N, N, False, None, "favourable"),
        (S, S, True, 1, "panic"),  # it shot recently and I do not see it
        (S, N, False, 5, "panic"),
        (S, N, True, 6, "retreated"),  # I have seen it and it did not shoot recently
        (S, N, True, None, "retreated"),
        (S, S, False, None, "search"),  # it sees me, but I have never seen it
        (S, N, False, 6, "search"),
    ],
)
def test_stage_contexts_are_decided_in_order(good, bad, seen, ago, stage):
    arena, marks = arena_of(PAIR)
    b = Battle(genes_storing_their_index(5), arena, selector=StageSelector())
    b.good.cell, b.bad.cell = marks["g"], marks["b"]
    b.good.facing, b.bad.facing = good, bad
    b.good.seen = seen
    if seen:
        b.good.enemy_cell = b.bad.cell
    b.t = 29  # the step played is 30
    b.good.heard_step = None if ago is None else 30 - ago
    b.step()
    assert STAGES[b.gene] == stage
    assert b.good.registers[3] == float(STAGES.index(stage))


def test_stage_selector_has_a_gene_for_each_stage_in_order():
    assert STAGES == ("normal", "favourable", "panic", "retreated", "search")
    assert StageSelector().genes == 5


# == The room contexts ============================================================

# Rooms C (left) and A (right), and floor in no room ('.', and the marks).
ROOMS = """
CCC.AAA
CCC.AAA
CC#g#AA
...b...
"""


def test_room_selector_has_one_gene_a_room_letter_in_letter_order_then_no_room():
    arena, marks = arena_of(ROOMS)
    selector = RoomSelector.for_arena(arena)
    assert selector.genes == 3
    b = Battle(genes_storing_their_index(3), arena, selector=selector)
    b.bad.cell, b.bad.facing = marks["b"], S  # facing S from the last row, it sees no cell
    for (x, y), gene in [((1, 1), 1), ((6, 2), 0), ((7, 3), 0), ((4, 1), 2), ((4, 3), 2)]:
        b.good.cell = arena.cell(x, y)
        b.step()
        assert b.gene == gene and b.good.registers[3] == float(gene), (x, y)


def test_room_selector_on_paper_has_the_four_rooms():
    arena = paper()
    selector = RoomSelector.for_arena(arena)
    assert selector.genes == 4
    letters = arena.map.text.split("\n")
    for c in range(0, arena.n, 7):
        x, y = arena.xy(c)
        assert selector.room_gene[c] == "ABCD".index(letters[y][x])


def test_room_selector_picks_by_the_cell_at_the_start_of_the_run():
    arena, marks = arena_of(ROOMS)
    programs = [compiled(f"DO_TWO(0, STORE_IN_REGISTER(3, {k}.0), MOVE_FORWARD)") for k in range(3)]
    b = Battle(programs, arena, selector=RoomSelector.for_arena(arena))
    b.bad.cell, b.bad.facing = marks["b"], S
    b.good.cell, b.good.facing = arena.cell(4, 1), E  # no room; it steps into room A
    b.step()
    assert b.gene == 2 and arena.xy(b.good.cell) == (5, 1)
    b.step()
    assert b.gene == 0 and b.good.registers[3] == 0.0
