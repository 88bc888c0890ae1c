"""The reference engine against ``docs/programs.md``: SNEAK_UP, the ``typed-sneak`` set's node.

SNEAK_UP steps towards the enemy's cell as last seen along a shortest path of legal
moves whose cells, but the soldier's own and the enemy's, the enemy does not see from
there with its facing as last seen; where there is none, it steps as
MOVE_TO(ENEMY_POSITION); before the enemy is seen it does not move.
"""

from .situations import NEVER_HIT, E, N, S, W, cell, scene, xy

# b (5,2) faces south; g (9,3) is outside its cone (76 degrees off its facing) and sees
# it facing west. The straight walk to b passes (7,3), 63 degrees off b's facing: seen.
FLANK = """
..........
....b.....
........g.
..........
.#........
"""

# A corridor: b sees every cell of it, and it is the only way to b: no hidden path.
CORRIDOR = """
b....g
#####.
......
"""

SET = "typed-sneak"


def _walk(main, bad_facing=S, steps=8):
    b = scene(FLANK, good=W, bad=bad_facing, main=main, pset=SET, rules=NEVER_HIT)
    cells = []
    for _ in range(steps):
        b.step()
        cells.append(b.good.cell)
        if b.arena.distance(b.good.cell, b.bad.cell) < 1.5:
            break
    return b, cells


def _seen_by_bad(b, cell, facing):
    return bool(b.arena.sees[facing - 1, b.bad.cell, cell])


def test_sneak_up_walks_to_the_enemy_out_of_its_sight():
    b, straight = _walk("MOVE_TO(ENEMY_POSITION)")
    assert not _seen_by_bad(b, b.marks["g"], S) and b.good.registers[2] == float(S)
    assert any(_seen_by_bad(b, c, S) for c in straight), "the straight walk must cross the cone"
    b, sneak = _walk("SNEAK_UP")
    assert [xy(b, c) for c in sneak] == [(8, 3), (7, 2), (6, 2)]  # W first: the lowest direction
    assert not any(_seen_by_bad(b, c, S) for c in sneak)
    assert len(sneak) == len(straight)  # no longer than the straight walk here


def test_sneak_up_does_not_move_before_the_enemy_is_seen():
    b = scene(FLANK, good=E, bad=S, main="SNEAK_UP", pset=SET, rules=NEVER_HIT)
    event = b.step()
    assert not b.good.seen and not event["moved"] and b.good.cell == b.marks["g"]


def test_sneak_up_reads_the_facing_as_last_seen():
    # seen facing south; then the enemy turns north unseen: the walk still avoids the
    # southern cone it knows of, not the one it cannot know
    b = scene(FLANK, good=W, bad=S, main="SNEAK_UP", pset=SET, rules=NEVER_HIT)
    b.good.facing = W
    b.look()
    b.bad.facing = N
    b.good.facing = E  # looks away: its start-of-run look sees nothing
    walk = []
    for _ in range(2):
        b.step()
        walk.append(xy(b, b.good.cell))
    assert b.good.registers[2] == float(S)
    assert walk == [(8, 3), (7, 2)]  # had it seen it facing north: (8, 4), (7, 4)


def test_sneak_up_steps_as_move_to_where_no_hidden_path_exists():
    for main in ("SNEAK_UP", "MOVE_TO(ENEMY_POSITION)"):
        b = scene(CORRIDOR, good=W, bad=E, main=main, pset=SET, rules=NEVER_HIT)
        b.step()
        assert xy(b, b.good.cell) == (5, 1), main


# I_CAN_SNEAK_UP, the typed-stealth set's condition: SNEAK_UP's step begins a hidden path
ASK = "IF(I_CAN_SNEAK_UP, SHOOT, NOTHING)"


def _asks(picture, good, bad):
    b = scene(picture, good=good, bad=bad, main=ASK, pset="typed-stealth", rules=NEVER_HIT)
    return b, b.step()["action"] == "SHOOT"


def test_i_can_sneak_up_is_true_where_a_hidden_path_exists():
    b, yes = _asks(FLANK, good=W, bad=S)
    assert b.good.seen and yes
    # and SNEAK_UP's step from there is the hidden one
    b = scene(FLANK, good=W, bad=S, main="SNEAK_UP", pset="typed-stealth", rules=NEVER_HIT)
    b.step()
    assert xy(b, b.good.cell) == (8, 3) and not _seen_by_bad(b, b.good.cell, S)


def test_i_can_sneak_up_is_false_where_sneak_up_would_walk_in():
    # the corridor: SNEAK_UP still steps (as MOVE_TO), but no hidden way exists
    b, yes = _asks(CORRIDOR, good=W, bad=E)
    assert b.good.seen and not yes
    b = scene(CORRIDOR, good=W, bad=E, main="SNEAK_UP", pset="typed-stealth", rules=NEVER_HIT)
    b.step()
    assert xy(b, b.good.cell) == (5, 1)


def test_i_can_sneak_up_is_false_before_the_enemy_is_seen():
    b, yes = _asks(FLANK, good=E, bad=S)  # facing away: it never saw the enemy
    assert not b.good.seen and not yes


def test_i_can_sneak_up_reads_the_facing_as_last_seen():
    # the corridor's enemy seen facing east (towards g: no hidden way), then turned west
    # unseen: the condition still reads the facing it knows
    b = scene(CORRIDOR, good=W, bad=E, main=ASK, pset="typed-stealth", rules=NEVER_HIT)
    b.look()
    b.bad.facing = W
    b.good.facing = E  # looks away: its start-of-run look sees nothing
    assert b.step()["action"] == "NOTHING"
    assert b.good.registers[2] == float(E)


# DISTANCE_TO_ENEMY, the stack-stalk set's number: the distance to the enemy as last seen
STALK = "stack-stalk"
MEASURE = "STORE_IN_REGISTER(3, DISTANCE_TO_ENEMY)"


def test_distance_to_enemy_is_the_distance_to_its_cell_once_seen():
    b = scene(FLANK, good=W, bad=S, main=MEASURE, pset=STALK, rules=NEVER_HIT)
    b.step()
    assert b.good.seen
    assert b.good.registers[3] == b.arena.distance(b.marks["g"], b.marks["b"]) == 17**0.5


def test_distance_to_enemy_is_zero_before_the_enemy_is_seen():
    b = scene(FLANK, good=E, bad=S, main=MEASURE, pset=STALK, rules=NEVER_HIT)
    b.good.registers[3] = 7.0
    b.step()
    assert not b.good.seen and b.good.registers[3] == 0.0


def test_distance_to_enemy_measures_from_where_i_stand_to_where_it_was_seen():
    b = scene(FLANK, good=W, bad=S, main=MEASURE, pset=STALK, rules=NEVER_HIT)
    b.look()
    b.good.cell, b.good.facing = cell(b, 8, 2), E  # looking away: unseen now
    b.step()
    assert not b.good_sees() and b.good.registers[3] == 3.0


def test_a_stack_stalker_walks_up_hidden_then_shoots():
    main = "IFGTZ(SUBTRACT(DISTANCE_TO_ENEMY, 1.5), SNEAK_UP, SHOOT)"
    b = scene(FLANK, good=W, bad=S, main=main, pset=STALK, rules=NEVER_HIT)
    actions, cells = [], []
    for _ in range(4):
        actions.append(b.step()["action"])
        cells.append(xy(b, b.good.cell))
    assert actions == ["SNEAK_UP", "SNEAK_UP", "SNEAK_UP", "SHOOT"]
    assert cells[:3] == [(8, 3), (7, 2), (6, 2)]  # the hidden walk of SNEAK_UP above


# IF_I_CAN_SNEAK_UP, the stack-stealth set's branch: I_CAN_SNEAK_UP in the stack set's form
STEALTH = "stack-stealth"
BRANCH = "IF_I_CAN_SNEAK_UP(SHOOT, MOVE_FORWARD)"


def _branches(picture, good, bad):
    b = scene(picture, good=good, bad=bad, main=BRANCH, pset=STEALTH, rules=NEVER_HIT)
    return b, b.step()["action"]


def test_if_i_can_sneak_up_takes_child_1_where_a_hidden_path_exists():
    b, action = _branches(FLANK, good=W, bad=S)
    assert b.good.seen and action == "SHOOT"


def test_if_i_can_sneak_up_takes_child_2_where_sneak_up_would_walk_in():
    b, action = _branches(CORRIDOR, good=W, bad=E)
    assert b.good.seen and action == "MOVE_FORWARD"


def test_if_i_can_sneak_up_takes_child_2_before_the_enemy_is_seen():
    b, action = _branches(FLANK, good=E, bad=S)
    assert not b.good.seen and action == "MOVE_FORWARD"


def test_if_i_can_sneak_up_answers_as_i_can_sneak_up_does():
    # the two sets' forms of the condition agree in every situation above
    for picture, good, bad in ((FLANK, W, S), (CORRIDOR, W, E), (FLANK, E, S), (FLANK, N, E)):
        _, typed = _asks(picture, good=good, bad=bad)
        _, action = _branches(picture, good=good, bad=bad)
        assert typed == (action == "SHOOT")
