"""Readable program listings: labels, parameter meanings, depth, hit counts, genes."""

import re

import numpy as np
import pytest

from soldier_deap.arena import get_arena
from soldier_deap.engine import jit
from soldier_deap.engine.play import play
from soldier_deap.programs import sets
from soldier_deap.programs.files import load_behaviour, parse_behaviour
from soldier_deap.programs.parse import parse_program
from soldier_deap.review.listing import behaviour_listing, describe, gene_order, listing

BATTLES = 40 if jit.DISABLED else 300

PLAIN = (
    "RETURN(STORE_IN_REGISTER(4, DISTANCE_IN_DIRECTION(2)), "
    "IF_I_CAN_SEE_IT(SHOOT, RECALL_REGISTER(0)), ADD(1.5, MY_X_POS), 0.0, 0.0)"
)
STACK = (
    "RETURN(DO_TWO(1, IFXGT(12, PUSH_TARGET_POSITION(7, 5), SHOOT), IFYGT(3, ADF1, "
    "MOVE_FORWARD)), DO_THREE(0, TURN_LEFT, RECALL_REGISTER(6), 2.25), 0.0, 0.0, 0.0)"
)
TYPED = (
    "RETURN(IF(X_GT(3), MOVE_TO(TARGET_POSITION(0, 1)), DO_TWO(0, TURN_LEFT, "
    "IF(NOT(Y_GT(20)), SHOOT, NOTHING))), 0.0, 0.0, 0.0, 0.0)"
)


def labels_of(text):
    """The label of each node line (index column and count column stripped)."""
    out = []
    for line in text.splitlines()[1:]:
        if line.endswith(":") or "body:" in line:
            continue
        out.append(line.split(None, 1)[1].strip())
    return out


@pytest.mark.parametrize(
    ("set_name", "line", "expected"),
    [
        (
            "plain",
            PLAIN,
            [
                "STORE_IN_REGISTER register 4",
                "DISTANCE_IN_DIRECTION relative direction right (2)",
                "IF_I_CAN_SEE_IT",
                "SHOOT",
                "RECALL_REGISTER register 0 (enemy's last x)",
                "ADD",
                "1.5",
                "MY_X_POS",
                "0.0",
                "0.0",
            ],
        ),
        (
            "stack",
            STACK,
            [
                "DO_TWO one child at random",
                "IFXGT x > 12",
                "PUSH_TARGET_POSITION ahead-left (7), 5 cells",
                "SHOOT",
                "IFYGT y > 3",
                "ADF1",
                "MOVE_FORWARD",
                "DO_THREE all children, the largest value",
                "TURN_LEFT",
                "RECALL_REGISTER register 6",
                "2.25",
                "0.0",
                "0.0",
                "0.0",
            ],
        ),
        (
            "typed",
            TYPED,
            [
                "IF",
                "X_GT x > 3",
                "MOVE_TO",
                "TARGET_POSITION ahead (0), 1 cell",
                "DO_TWO all children, the largest value",
                "TURN_LEFT",
                "IF",
                "NOT",
                "Y_GT y > 20",
                "SHOOT",
                "NOTHING",
                "0.0",
                "0.0",
                "0.0",
                "0.0",
            ],
        ),
    ],
)
def test_labels_show_parameters_by_meaning(set_name, line, expected):
    pset = sets.get_pset(set_name)
    tree = parse_program(line, pset)
    text = listing(tree, pset)
    assert text.splitlines()[0].startswith(f"program ({set_name} set): {len(tree)} nodes")
    assert labels_of(text) == expected  # one line a node, parameters folded in
    for title in ("main:", "ADF1 body:", "ADF2 body:", "ADF3 body:", "ADF4 body:"):
        assert title in text.splitlines()


def test_lines_are_indented_by_depth_and_numbered_by_tree_index():
    pset = sets.get_pset("stack")
    tree = parse_program(STACK, pset)
    lines = [line for line in listing(tree, pset).splitlines() if line[:1] == " "]
    infos = describe(tree)[1:]
    assert len(lines) == len(infos)
    for line, info in zip(lines, infos, strict=True):
        index, rest = re.fullmatch(r"\s*(\d+)  (.*)", line).groups()
        assert int(index) == info.index
        assert len(rest) - len(rest.lstrip(" ")) == 2 * (info.depth - 1)
        assert rest.strip() == info.label
    assert [info.body for info in infos if info.depth == 1] == ["main", "ADF1", "ADF2", "ADF3",
                                                                "ADF4"]  # fmt: skip


def test_hit_counts_in_a_column_and_never_evaluated_marked():
    behaviour = load_behaviour("scout")
    tree, pset = behaviour.tree, behaviour.pset()
    _, counts = play(tree, get_arena("paper"), seed=1, battles=BATTLES, hit_counts=True)
    text = listing(tree, pset, counts)
    assert f"({int(counts[0]):,} runs)" in text.splitlines()[0]
    lines = [line for line in text.splitlines() if line[:1] == " "]
    for line, info in zip(lines, describe(tree)[1:], strict=True):
        count = int(counts[info.index])
        assert line.endswith("0 never" if count == 0 else f"{count:,}")
    assert "ADF2 body: (never called)" in text
    assert behaviour_listing(behaviour, counts) == text
    with pytest.raises(ValueError, match="hit counts for a tree of"):
        listing(tree, pset, counts[:-1])


@pytest.mark.parametrize(
    "context",
    ["rooms", "stages", "nearest xy"],
)
def test_genes_get_one_block_each_with_counts_in_play_order(context):
    arena = get_arena("paper")
    labels = {"rooms": "DBCA", "stages": ["search", "panic", "normal", "favourable", "retreated"]}
    genes = labels.get(context, ["4 6", "15 12"])
    text = f"# set: stack\n# context: {context}\n" + "".join(
        f"gene {label}: RETURN(IFXGT({3 + i}, MOVE_FORWARD, DO_TWO(0, TURN_LEFT, SHOOT)),"
        f" 0.0, 0.0, 0.0, 0.0)\n"
        for i, label in enumerate(genes)
    )
    behaviour = parse_behaviour(text, source="genes.txt")
    trees, selector = behaviour.for_arena(arena)
    assert [next(i for i, t in enumerate(behaviour.trees) if t is tree) for tree in trees] == (
        gene_order(behaviour)
    )
    _, counts = play(trees, arena, seed=2, battles=BATTLES, selector=selector, hit_counts=True)
    out = behaviour_listing(behaviour, counts)
    assert out.startswith(f"genes.txt: {len(genes)} genes, context {context}")
    by_tree = {id(t): c for t, c in zip(trees, counts, strict=True)}
    blocks = out.split("== gene ")[1:]
    assert len(blocks) == len(genes)
    for i, (block, tree) in enumerate(zip(blocks, behaviour.trees, strict=True)):
        head, body = block.split(" ==\n", 1)
        assert head.startswith(f"{i + 1}, ")
        assert str(genes[i]).split()[0] in head
        assert body.rstrip("\n") == listing(tree, behaviour.pset(), by_tree[id(tree)]).rstrip()
    assert sum(int(np.asarray(c)[0]) for c in counts) > 0
    with pytest.raises(ValueError, match="genes"):
        behaviour_listing(behaviour, counts[:1])
