"""The reference engine against RULES.md section 6, The bad soldier.

Each test is named for the rule it checks; situations are pictures (see
:mod:`tests.engine.situations`).
"""

from soldier_deap.engine.reference import Battle

from .situations import (
    NEVER_HIT,
    ROW,
    E,
    N,
    ScriptedStream,
    W,
    compiled,
    hit_p,
    paper,
    scene,
    use,
)

# == Section 6: the bad soldier ==============================================


def test_bad_turns_to_the_shot_of_the_step_before_even_if_it_cannot_see_that_cell():
    picture = """
    .......
    .b.#.g.
    .......
    """
    b = scene(picture, good=W, bad=N, main="SHOOT")
    assert not b.arena.los[b.good.cell, b.bad.cell]
    draws = b.stream.draws
    b.step()
    assert b.bad.facing == N  # it hears now and turns when it next decides
    use(b, "0.0")
    event = b.step()
    assert b.bad.facing == E and not event["bad_shot"]
    b.bad.facing = N
    b.step()
    assert b.bad.facing == N  # no shot in the step before: it does not turn
    assert b.stream.draws == draws


def test_bad_turns_to_the_shot_then_shoots_when_it_sees():
    picture = """
    .......
    .b...g.
    ...#...
    """
    b = scene(picture, good=W, bad=W, main="SHOOT", rules=NEVER_HIT)
    assert b.good_sees() and not b.bad_sees()
    event = b.step()
    assert event["good_shot"] and not event["bad_shot"]
    use(b, "0.0")
    event = b.step()
    assert b.bad.facing == E and event["bad_shot"]
    assert b.good.heard_step == 2 and b.good.heard_direction == W
    assert b.bad.cell == b.marks["b"]


def test_the_bad_soldier_fires_whenever_it_sees_and_is_never_moving():
    b = scene(ROW, good=E, bad=W, main="SHOOT", rules=NEVER_HIT)
    events = [b.step() for _ in range(5)]
    assert all(e["bad_shot"] for e in events)
    p = hit_p(3.0)
    b = scene(ROW, good=E, bad=E, main="SHOOT")
    b.stream = ScriptedStream([1.01 * 0.6 * p])  # no moving factor on a shot at the bad soldier
    assert b.step()["good_hit"]


def test_the_bad_soldier_never_moves():
    arena = paper()
    walker = "IFGTZ(TURN_LEFT, SHOOT, IFGTZ(DISTANCE_IN_DIRECTION(0), MOVE_FORWARD, TURN_RIGHT))"
    program = compiled(walker, "plain")
    for index in range(5):
        b = Battle([program], arena, seed=1, index=index)
        start = b.bad.cell
        record = b.play()
        assert b.bad.cell == start
        assert record.cells >= 1
