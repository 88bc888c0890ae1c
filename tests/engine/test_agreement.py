"""The fast engine agrees with the reference engine battle by battle.

Random trees of all three sets (DEAP's generators at several depths, fixed
seeds) on every shipped map, hand trees that use every node kind, ADFs and DO
nodes in both modes, small stacks, non-default rules, and multi-gene
individuals with each selector kind. Sizes shrink without the JIT.
"""

import random

import numpy as np
import pytest

from soldier_deap import contexts
from soldier_deap.arena import get_arena, shipped_maps
from soldier_deap.engine import jit
from soldier_deap.engine import play as fast
from soldier_deap.engine.reference import play_reference
from soldier_deap.programs import sets
from soldier_deap.programs.parse import parse_program
from soldier_deap.records import Outcomes
from soldier_deap.rules import DEFAULT_RULES, Rules


def size(compiled, plain):
    """The test size: ``compiled`` under numba, ``plain`` without the JIT."""
    return plain if jit.DISABLED else compiled


EXAMPLE = (
    "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT, MOVE_FORWARD))),"
    " 0.0, 0.0, 0.0, 0.0)"
)

# Hand trees that, together, use every node of their set (see test_hand_trees_cover_every_node).
PLAIN_TREES = [
    "RETURN(IF_I_CAN_SEE_IT(SHOOT, IFGTZ(TURN_LEFT, SHOOT, MOVE_FORWARD)), 0.0, 0.0, 0.0, 0.0)",
    "RETURN(IF_WE_SEE_EACH_OTHER(SHOOT, IF_I_CAN_SEE_IT(IF_I_AM_HURT(SHOOT, "
    "IFGTZ(SUBTRACT(ADF4, MY_X_POS), SHOOT, MOVE_RIGHT)), IF_I_HAVE_SEEN_IT(IFGTZ(SUBTRACT("
    "STORE_IN_REGISTER(3, ADD(RECALL_REGISTER(3), 1.0)), 3.5), ADF2, ADF1), ADF3))), "
    "IFGTZ(TURN_LEFT, SHOOT, IFGTZ(TURN_LEFT, SHOOT, IFGTZ(SUBTRACT(DISTANCE_IN_DIRECTION(0), "
    "2.0), MOVE_FORWARD, UNDO_MOVE))), "
    "IF_I_HAVE_HURT_IT(MOVE_BACKWARD, IFGTZ(SUBTRACT(MY_Y_POS, RECALL_REGISTER(1)), MOVE_LEFT, "
    "MOVE_RIGHT)), "
    "IFGTZ(TURN_AROUND, SHOOT, IFGTZ(DISTANCE_IN_DIRECTION(2), MOVE_RIGHT, "
    "IFGTZ(DISTANCE_IN_DIRECTION(6), MOVE_LEFT, UNDO_MOVE))), "
    "ADD(MY_DIRECTION, -12.5))",
    "RETURN(IF_I_CAN_SEE_IT(IF_I_AM_HURT(MOVE_BACKWARD, SHOOT), IFGTZ(SUBTRACT(TURN_RIGHT, "
    "SUBTRACT(MY_X_POS, MY_X_POS)), SHOOT, IFGTZ(SUBTRACT(DISTANCE_IN_DIRECTION(0), 1.0), "
    "MOVE_FORWARD, TURN_AROUND))), "
    "0.0, 0.0, 0.0, 0.0)",
]

STACK_TREES = [
    # an explorer that walks to points ahead of it and shoots on sight
    "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT, "
    "IF_IWG_CLOSE(DO_TWO(0, POP_IWG, DO_TWO(0, PUSH_TARGET_POSITION(0, 6), MOVE_TO_IWG)), "
    "IFGTZ(DISTANCE_TO_IWG, MOVE_TO_IWG, DO_TWO(0, PUSH_TARGET_POSITION(2, 8), MOVE_TO_IWG)))))),"
    " 0.0, 0.0, 0.0, 0.0)",
    # breadcrumbs on IHB, an action inside an ADF body, a random DO
    "RETURN(IF_I_CAN_SEE_IT(ADF1, DO_THREE(0, PUSH_MY_POSITION, TURN_RIGHT, IF_I_CAN_SEE_IT("
    "ADF1, IFGTZ(SUBTRACT(DISTANCE_IN_DIRECTION(0), 1.5), MOVE_FORWARD, DO_TWO(1, MOVE_TO_IHB, "
    "TURN_AROUND))))), SHOOT, 0.0, 0.0, 0.0)",
    # every stack node
    "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_THREE(0, PUSH_MY_POSITION, IF_I_HAVE_SEEN_IT(DO_TWO(0, "
    "PUSH_SAFE_POSITION, TURN_TO_IWG), DO_TWO(1, TURN_LEFT, TURN_TO_IHB)), IF_I_CAN_SEE_IT(SHOOT, "
    "IFXGT(10, IF_IWG_CLOSE(DO_TWO(0, POP_IWG, ADF1), MOVE_TO_IWG), IFYGT(9, DO_THREE(1, "
    "MOVE_TO_IHB, UNDO_MOVE, ADF1), IF_IHB_CLOSE(DO_TWO(0, POP_IHB, MOVE_FORWARD), IFGTZ("
    "SUBTRACT(DISTANCE_TO_IHB, DISTANCE_TO_IWG), MOVE_TO_IHB, MOVE_TO_IWG))))))), "
    "DO_TWO(0, PUSH_TARGET_POSITION(1, 7), MOVE_TO_IWG), 0.0, 0.0, 0.0)",
    # retreats to safe cells when hurt, searches with a random walk otherwise
    "RETURN(IF_I_CAN_SEE_IT(IF_I_AM_HURT(DO_TWO(0, PUSH_SAFE_POSITION, MOVE_TO_IWG), SHOOT), "
    "DO_THREE(1, TURN_LEFT, TURN_RIGHT, IFGTZ(DISTANCE_IN_DIRECTION(0), MOVE_FORWARD, "
    "DO_THREE(1, MOVE_LEFT, MOVE_RIGHT, MOVE_BACKWARD)))), 0.0, 0.0, 0.0, 0.0)",
]

TYPED_TREES = [
    "RETURN(IF(OR(I_CAN_SEE_IT, AND(I_HAVE_SEEN_IT, GTZ(TURN_TO(ENEMY_POSITION)))), "
    "IF(WE_SEE_EACH_OTHER, SHOOT, IF(I_AM_HURT, MOVE_TO(SAFE_POSITION), SHOOT)), "
    "DO_THREE(0, PUSH_IHB(MY_POSITION), IF_NUMBER(IWG_CLOSE, ADF1, PUSH_IWG(TARGET_POSITION(0, "
    "7))), IF(CLOSE(TOP_IWG), DO_TWO(1, POP_IWG, MOVE_TO_IHB), IF(X_GT(10), MOVE_TO_IWG, "
    "IF(Y_GT(10), MOVE_TO(TOP_IWG), IFGTZ(SUBTRACT(DISTANCE_TO(TOP_IHB), DISTANCE_TO_IWG), "
    "IF(IHB_CLOSE, NOTHING, MOVE_FORWARD), IF(I_HAVE_HURT_IT, UNDO_MOVE, "
    "MOVE_TO(TOP_IWG)))))))), ADD(STORE_IN_REGISTER(4, TURN_LEFT), ADD(POP_IHB, "
    "DISTANCE_TO_IHB)), 0.0, 0.0, 0.0)",
    "RETURN(IFGTZ(ADD(ADF2, ADD(ADF3, SUBTRACT(ADF4, MY_Y_POS))), IF(I_CAN_SEE_IT, SHOOT, "
    "DO_TWO(1, TURN_RIGHT, MOVE_LEFT)), IF(OR(IHB_CLOSE, NOT(I_HAVE_SEEN_IT)), DO_TWO(0, "
    "TURN_AROUND, MOVE_RIGHT), DO_THREE(1, MY_X_POS, POP_IWG, MOVE_BACKWARD))), 0.0, "
    "IF_NUMBER(AND(X_GT(5), NOT(Y_GT(15))), STORE_IN_REGISTER(5, ADD(RECALL_REGISTER(5), "
    "MY_DIRECTION)), SUBTRACT(DISTANCE_IN_DIRECTION(3), RECALL_REGISTER(0))), "
    "ADD(ADD(TURN_TO_IHB, TURN_TO_IWG), ADD(PUSH_MY_POSITION, PUSH_SAFE_POSITION)), "
    "ADD(PUSH_TARGET_POSITION(4, 3), MY_DIRECTION))",
    "RETURN(IF(I_CAN_SEE_IT, SHOOT, DO_TWO(0, TURN_LEFT, IF(I_CAN_SEE_IT, SHOOT, "
    "MOVE_FORWARD))), 0.0, 0.0, 0.0, 0.0)",
]

SNEAK_TREES = [
    # typed_stalker, walking up by SNEAK_UP
    "RETURN(IF(GTZ(ADD(ADD(TURN_LEFT, TURN_LEFT), ADD(TURN_LEFT, TURN_LEFT))), DO_TWO(0, "
    "TURN_TO(ENEMY_POSITION), IF(OR(WE_SEE_EACH_OTHER, I_HAVE_HURT_IT), SHOOT, "
    "IF(GTZ(SUBTRACT(DISTANCE_TO(ENEMY_POSITION), 1.5)), SNEAK_UP, SHOOT))), IF(I_HAVE_SEEN_IT, "
    "SNEAK_UP, IF(GTZ(SUBTRACT(DISTANCE_TO_IWG, 1.5)), MOVE_TO_IWG, DO_THREE(0, TURN_RIGHT, "
    "PUSH_TARGET_POSITION(1, 19), MOVE_TO_IWG)))), 0.0, 0.0, 0.0, 0.0)",
    # sneaks before it has seen the enemy (no move), and shoots blind now and then, so
    # the enemy turns and the facing it is known by changes
    "RETURN(IF(I_CAN_SEE_IT, IF(CLOSE(ENEMY_POSITION), SHOOT, SNEAK_UP), IF(I_HAVE_SEEN_IT, "
    "DO_TWO(1, TURN_RIGHT, IFGTZ(SUBTRACT(MY_Y_POS, 9.5), SHOOT, SNEAK_UP)), DO_TWO(0, "
    "TURN_LEFT, IF(I_CAN_SEE_IT, SNEAK_UP, IF(X_GT(10), MOVE_FORWARD, IF(Y_GT(10), SNEAK_UP, "
    "MOVE_TO(TARGET_POSITION(0, 9)))))))), 0.0, 0.0, 0.0, 0.0)",
]

STEALTH_TREES = [
    # breaks off a mutual sighting where it can come round hidden, else fights; shoots
    # blind now and then, so the facing it knows (and the hidden ways) change
    "RETURN(IF(I_CAN_SEE_IT, IF(AND(WE_SEE_EACH_OTHER, AND(I_CAN_SNEAK_UP, "
    "NOT(CLOSE(ENEMY_POSITION)))), SNEAK_UP, IF(CLOSE(ENEMY_POSITION), SHOOT, IF("
    "I_CAN_SNEAK_UP, SNEAK_UP, SHOOT))), IF(I_HAVE_SEEN_IT, DO_TWO(1, TURN_RIGHT, IF("
    "I_CAN_SNEAK_UP, SNEAK_UP, SHOOT)), DO_TWO(0, TURN_LEFT, IF(I_CAN_SNEAK_UP, SHOOT, "
    "IF(X_GT(10), MOVE_FORWARD, MOVE_TO(TARGET_POSITION(0, 9))))))), 0.0, 0.0, 0.0, 0.0)",
]

STACK_SNEAK_TREES = [
    # shoots from close in or when seen, walks up by SNEAK_UP otherwise, explores before
    "RETURN(IF_I_CAN_SEE_IT(IF_WE_SEE_EACH_OTHER(SHOOT, DO_TWO(1, SHOOT, SNEAK_UP)), "
    "IF_I_HAVE_SEEN_IT(DO_TWO(0, TURN_RIGHT, SNEAK_UP), DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT("
    "SNEAK_UP, IFGTZ(SUBTRACT(DISTANCE_TO_IWG, 1.5), MOVE_TO_IWG, DO_THREE(0, TURN_RIGHT, "
    "PUSH_TARGET_POSITION(1, 19), MOVE_TO_IWG)))))), "
    "0.0, 0.0, 0.0, 0.0)",
    # SNEAK_UP as a number inside arithmetic and an ADF body: the run ends there
    "RETURN(IFGTZ(SUBTRACT(MY_Y_POS, 9.5), IF_I_HAVE_SEEN_IT(ADD(ADF1, SHOOT), "
    "MOVE_FORWARD), DO_THREE(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT, TURN_RIGHT), "
    "IFXGT(10, ADF1, MOVE_BACKWARD))), IF_I_HAVE_HURT_IT(SHOOT, SNEAK_UP), 0.0, 0.0, 0.0)",
]

STACK_STALK_TREES = [
    # the typed stalker's walk-up in the stack set: sneak up unseen, shoot from close in
    "RETURN(IF_I_CAN_SEE_IT(IF_WE_SEE_EACH_OTHER(SHOOT, IFGTZ(SUBTRACT(DISTANCE_TO_ENEMY, "
    "1.5), SNEAK_UP, SHOOT)), IF_I_HAVE_SEEN_IT(IFGTZ(SUBTRACT(DISTANCE_TO_ENEMY, 4.0), "
    "SNEAK_UP, DO_TWO(0, TURN_TO_IWG, SHOOT)), DO_TWO(0, TURN_LEFT, IF_I_CAN_SEE_IT(SHOOT, "
    "IFGTZ(SUBTRACT(DISTANCE_TO_IWG, 1.5), MOVE_TO_IWG, DO_THREE(0, TURN_RIGHT, "
    "PUSH_TARGET_POSITION(1, 19), MOVE_TO_IWG)))))), "
    "STORE_IN_REGISTER(4, DISTANCE_TO_ENEMY), 0.0, 0.0, 0.0)",
]

STACK_STEALTH_TREES = [
    # the stealth plan in the stack set: breaks off a mutual sighting where it can come
    # round hidden, walks up unseen, shoots from close in; shoots blind now and then, so
    # the facing it knows (and the hidden ways) change
    "RETURN(IF_I_CAN_SEE_IT(IF_WE_SEE_EACH_OTHER(IFGTZ(SUBTRACT(DISTANCE_TO_ENEMY, 1.5), "
    "IF_I_CAN_SNEAK_UP(SNEAK_UP, SHOOT), SHOOT), IFGTZ(SUBTRACT(DISTANCE_TO_ENEMY, 1.5), "
    "IF_I_CAN_SNEAK_UP(SNEAK_UP, SHOOT), SHOOT)), IF_I_HAVE_SEEN_IT(DO_TWO(1, TURN_RIGHT, "
    "IF_I_CAN_SNEAK_UP(SNEAK_UP, SHOOT)), DO_TWO(0, TURN_LEFT, IF_I_CAN_SNEAK_UP(SHOOT, "
    "IFXGT(10, MOVE_FORWARD, IFGTZ(SUBTRACT(DISTANCE_TO_IWG, 1.5), MOVE_TO_IWG, DO_THREE(0, "
    "TURN_RIGHT, PUSH_TARGET_POSITION(0, 9), MOVE_TO_IWG))))))), "
    "0.0, 0.0, 0.0, 0.0)",
]

HAND_TREES = {
    "plain": PLAIN_TREES,
    "stack": STACK_TREES,
    "typed": TYPED_TREES,
    "typed-sneak": SNEAK_TREES,
    "typed-stealth": STEALTH_TREES,
    "stack-sneak": STACK_SNEAK_TREES,
    "stack-stalk": STACK_STALK_TREES,
    "stack-stealth": STACK_STEALTH_TREES,
}
INCLUDED = {  # trees of a set in another
    "stack": PLAIN_TREES,
    "stack-sneak": PLAIN_TREES + STACK_TREES,
    "stack-stalk": PLAIN_TREES + STACK_TREES + STACK_SNEAK_TREES,
    "stack-stealth": PLAIN_TREES + STACK_TREES + STACK_SNEAK_TREES + STACK_STALK_TREES,
    "typed-sneak": TYPED_TREES,
    "typed-stealth": TYPED_TREES + SNEAK_TREES,
}


def parse(line, pset):
    """Parse a behaviour line with ``pset``."""
    return parse_program(line, pset)


def reference(trees, pset, arena, rules, seed, battles, first=0, selector=None):
    """Outcomes of the reference engine on battles ``first .. first + battles - 1``."""
    records = play_reference(
        trees, pset, arena, rules, seed, range(first, first + battles), selector=selector
    )
    return Outcomes.from_records(records)


def assert_same(expected, got, label=""):
    """Both outcomes equal battle by battle; the message names the first differing battles."""
    differ = expected.equal_battles(got)
    assert not differ, (
        f"{label}: {len(differ)} battles differ, first {differ[:5]}: "
        f"reference {expected.record(differ[0])} fast {got.record(differ[0])}"
    )


MAPS = shipped_maps()
SET_NAMES = ("plain", "stack", "typed", "typed-sneak", "typed-stealth")
SEED_OF = {(s, m): 10 * i + j for i, s in enumerate(SET_NAMES) for j, m in enumerate(MAPS)}
ODD_RULES = Rules(
    steps=30,
    registers=6,
    stack_size=2,
    hit_base=0.75,
    hit_slope=0.03,
    hit_floor=0.2,
    injured_factor=0.5,
    moving_factor=0.35,
)


def random_trees(pset, count, seed):
    """``count`` random programs of ``pset``, depths 2..8 in turn, by each DEAP generator."""
    rng = random.Random(seed)
    kinds = ("half_and_half", "grow", "full")
    return [
        sets.gen_program(pset, min(1 + k % 3, 2 + k % 7), 2 + k % 7, rng=rng, kind=kinds[k % 3])
        for k in range(count)
    ]


@pytest.mark.parametrize("map_name", MAPS)
@pytest.mark.parametrize("set_name", SET_NAMES)
def test_random_trees(set_name, map_name):
    pset = sets.get_pset(set_name)
    arena = get_arena(map_name)
    battles = size(50, 15)
    for k, tree in enumerate(random_trees(pset, size(14, 4), seed=SEED_OF[set_name, map_name])):
        expected = reference(tree, pset, arena, DEFAULT_RULES, seed=k, battles=battles)
        got = fast.play(tree, arena, DEFAULT_RULES, seed=k, battles=battles)
        assert_same(expected, got, f"{set_name} {map_name} tree {k}: {tree}")


@pytest.mark.parametrize("set_name", SET_NAMES)
def test_random_trees_odd_rules(set_name):
    pset = sets.make_pset(set_name, ODD_RULES)
    arena = get_arena("paper")
    battles = size(60, 15)
    for k, tree in enumerate(random_trees(pset, size(14, 4), seed=11)):
        expected = reference(tree, pset, arena, ODD_RULES, seed=5, battles=battles, first=1000)
        got = fast.play(tree, arena, ODD_RULES, seed=5, battles=battles, first_battle=1000)
        assert_same(expected, got, f"{set_name} tree {k}: {tree}")


def test_hand_trees_cover_every_node():
    for set_name, lines in HAND_TREES.items():
        pset = sets.get_pset(set_name)
        lines = lines + INCLUDED.get(set_name, [])
        used = {node.name for line in lines for node in parse(line, pset)}
        missing = set(pset.nodes) - used
        assert not missing, f"{set_name} hand trees never use {sorted(missing)}"


HAND_CASES = [
    (set_name, i, map_name, rules)
    for set_name, lines in HAND_TREES.items()
    for i in range(len(lines))
    for map_name, rules in (
        ("paper", DEFAULT_RULES),
        ("paper", ODD_RULES),
        ("paper", Rules(stack_size=3)),
        *((m, DEFAULT_RULES) for m in MAPS if m != "paper"),
    )
]


@pytest.mark.parametrize(
    "set_name, i, map_name, rules",
    HAND_CASES,
    ids=[f"{s}{i}-{m}-{'default' if r == DEFAULT_RULES else r.steps}" for s, i, m, r in HAND_CASES],
)
def test_hand_trees(set_name, i, map_name, rules):
    pset = sets.make_pset(set_name, rules)
    tree = parse(HAND_TREES[set_name][i], pset)
    arena = get_arena(map_name)
    battles = size(150, 30)
    expected = reference(tree, pset, arena, rules, seed=3, battles=battles)
    got = fast.play(tree, arena, rules, seed=3, battles=battles)
    assert_same(expected, got, f"{set_name} hand tree {i} on {map_name}")


def test_hand_trees_reach_interesting_battles():
    """The hand trees win, lose, take hits and walk: their battles test something."""
    pset = sets.get_pset("stack")
    arena = get_arena("paper")
    outcomes = [fast.play(parse(line, pset), arena, battles=size(300, 30)) for line in STACK_TREES]
    assert sum(int(o.win.sum()) for o in outcomes) > 0
    assert sum(int(o.loss.sum()) for o in outcomes) > 0
    assert max(int(o.cells.max()) for o in outcomes) > 10


def test_full_stacks_drop_oldest():
    """A stack of 2 cells that is pushed every step: pops and moves use the kept cells."""
    rules = Rules(stack_size=2)
    pset = sets.make_pset("stack", rules)
    line = (
        "RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_THREE(0, PUSH_MY_POSITION, PUSH_TARGET_POSITION(2, 4), "
        "DO_THREE(1, DO_TWO(0, POP_IHB, MOVE_TO_IHB), DO_TWO(0, PUSH_TARGET_POSITION(0, 9), "
        "MOVE_TO_IWG), DO_TWO(0, POP_IWG, MOVE_TO_IWG)))), 0.0, 0.0, 0.0, 0.0)"
    )
    tree = parse(line, pset)
    arena = get_arena("paper")
    battles = size(200, 30)
    assert_same(
        reference(tree, pset, arena, rules, seed=9, battles=battles),
        fast.play(tree, arena, rules, seed=9, battles=battles),
        "stack of 2",
    )


def test_nested_adf_calls():
    """An unrepaired tree whose ADF2 body calls ADF1: both engines follow the call."""
    pset = sets.get_pset("stack")
    tree = parse(
        "RETURN(IF_I_CAN_SEE_IT(SHOOT, ADD(ADF2, MOVE_FORWARD)), SHOOT, "
        "IFGTZ(TURN_LEFT, 0.0, 1.0), 0.0, 0.0)",
        pset,
    )
    zero = [i for i, node in enumerate(tree) if node.name == sets.CONSTANT][0]
    tree[zero] = pset.mapping["ADF1"]  # IFGTZ(TURN_LEFT, ADF1, 1.0)
    arena = get_arena("paper")
    battles = size(100, 20)
    assert_same(
        reference(tree, pset, arena, DEFAULT_RULES, seed=1, battles=battles),
        fast.play(tree, arena, seed=1, battles=battles),
        "nested ADF",
    )


def test_large_seed_and_indices():
    pset = sets.get_pset("stack")
    tree = parse(STACK_TREES[2], pset)
    arena = get_arena("paper")
    seed, first, battles = 2**63 + 12345, 10**12, size(60, 15)
    assert_same(
        reference(tree, pset, arena, DEFAULT_RULES, seed, battles, first=first),
        fast.play(tree, arena, seed=seed, battles=battles, first_battle=first),
        "large seed",
    )


def _genes(set_name, count, seed):
    pset = sets.get_pset(set_name)
    hand = [parse(line, pset) for line in HAND_TREES[set_name]]
    return pset, [t if k % 2 else hand[k % len(hand)] for k, t in
                  enumerate(random_trees(pset, count, seed))]  # fmt: skip


def _nearest(space, genes, seed):
    low, high = contexts.space_bounds(space, DEFAULT_RULES)
    points = np.random.default_rng(seed).uniform(low, high, size=(genes, len(low)))
    boolean = [name in contexts.BOOLEAN_DIMENSIONS for name in contexts.SPACES[space][1]]
    points[:, boolean] = np.round(points[:, boolean])
    return contexts.NearestPoint(space, points, contexts.space_scales(space, DEFAULT_RULES))


SELECTORS = ["xy", "generic", "room", "stage"]


@pytest.mark.parametrize("set_name", ["stack", "typed"])
@pytest.mark.parametrize("kind", SELECTORS)
def test_multi_gene(kind, set_name):
    arena = get_arena("paper" if kind != "room" else MAPS[0])
    if kind == "room":
        selector = contexts.RoomSelector.for_arena(arena)
        count = selector.genes
    elif kind == "stage":
        selector, count = contexts.StageSelector(), len(contexts.STAGES)
    else:
        count = 4
        selector = _nearest(kind, count, seed=len(kind))
    pset, genes = _genes(set_name, count, seed=count)
    battles = size(120, 30)
    expected = reference(genes, pset, arena, DEFAULT_RULES, 4, battles, selector=selector)
    got = fast.play(genes, arena, seed=4, battles=battles, selector=selector)
    assert_same(expected, got, f"{kind} selector, {set_name} genes")
    # the selector switched genes at least once over these battles
    _, counts = fast.play(genes, arena, seed=4, battles=battles, selector=selector, hit_counts=True)
    assert sum(int(c[0] > 0) for c in counts) > 1


def test_multi_gene_every_map():
    for map_name in MAPS:
        arena = get_arena(map_name)
        selector = contexts.RoomSelector.for_arena(arena)
        pset, genes = _genes("plain", selector.genes, seed=2)
        battles = size(60, 15)
        assert_same(
            reference(genes, pset, arena, DEFAULT_RULES, 8, battles, selector=selector),
            fast.play(genes, arena, seed=8, battles=battles, selector=selector),
            f"rooms of {map_name}",
        )
