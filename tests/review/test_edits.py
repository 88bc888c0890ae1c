import json
import os
import subprocess
import sys

import pytest
from deap import gp

from soldier_deap.arena import get_arena
from soldier_deap.programs import sets
from soldier_deap.programs.files import load_behaviour
from soldier_deap.programs.parse import parse_program
from soldier_deap.review import testing
from soldier_deap.review.edits import (
    EDITS_BY_SET,
    STACK_WALK_UP_EDITS,
    WALK_UP_EDITS,
    edit_table,
    format_edit_table,
    replace_nodes,
)
from soldier_deap.review.engagements import engagements
from soldier_deap.rules import Rules

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))


def test_replace_nodes_puts_the_subtree_at_every_node_the_height_allows():
    behaviour = load_behaviour("champion_typed")
    pset = behaviour.pset()
    tree = behaviour.tree
    shoots = sum(node.name == "SHOOT" for node in tree)
    subtree = "IF(WE_SEE_EACH_OTHER, SHOOT, NOTHING)"
    new, count = replace_nodes(tree, "SHOOT", subtree, pset)
    # each replaced SHOOT brings 4 nodes (IF, WE_SEE_EACH_OTHER, its SHOOT, NOTHING)
    assert len(new) == len(tree) + 3 * count
    assert sum(node.name == "SHOOT" for node in new) == shoots
    assert sum(node.name == "NOTHING" for node in new) == count + sum(
        node.name == "NOTHING" for node in tree
    )
    assert new.height <= Rules().max_height
    assert count == shoots  # one level more fits everywhere
    assert str(parse_program(str(new), pset)) == str(new)
    # the champion is at the height limit: some SHOOTs are too deep for three more levels
    deep = WALK_UP_EDITS["walk up, shoot when seen or within 5 cells"]
    kept, some = replace_nodes(tree, "SHOOT", deep, pset)
    assert 0 < some < shoots and kept.height <= Rules().max_height
    tall, every = replace_nodes(tree, "SHOOT", deep, pset, Rules(max_height=40))
    assert every == shoots and tall.height > Rules().max_height
    unchanged, none = replace_nodes(tree, "UNDO_MOVE", "SHOOT", pset)
    assert none == 0 and str(unchanged) == str(tree)


def test_replace_nodes_refuses_a_subtree_of_another_type_or_a_node_with_children():
    behaviour = load_behaviour("champion_typed")
    pset = behaviour.pset()
    with pytest.raises(ValueError, match="is not of MY_X_POS's type"):
        replace_nodes(behaviour.tree, "MY_X_POS", "SHOOT", pset)
    with pytest.raises(ValueError, match="gives a Cell where a Action is needed"):
        replace_nodes(behaviour.tree, "SHOOT", "ENEMY_POSITION", pset)
    with pytest.raises(ValueError, match="has children"):
        replace_nodes(behaviour.tree, "IFGTZ", "SHOOT", pset)


def test_edit_table_tests_the_program_and_each_edit_on_the_same_battles():
    behaviour = load_behaviour("champion_typed")
    arena = get_arena("paper")
    rows = edit_table(behaviour, arena, 300, seed=4)
    assert [row["label"] for row in rows] == ["unchanged", *WALK_UP_EDITS]
    alone = testing.test_behaviour(behaviour, arena, 300, 4, bar=False)
    assert rows[0]["rates"]["success"]["count"] == alone.wins
    assert rows[0]["replaced"] == 0 and rows[0]["nodes"] == len(behaviour.tree)
    assert all(row["replaced"] > 0 and row["rates"]["n"] == 300 for row in rows[1:])
    text = format_edit_table(rows)
    assert text.count("\n") == len(rows) + 2 and "| unchanged | 0 |" in text
    assert isinstance(behaviour.tree, gp.PrimitiveTree)  # the loaded program is not changed
    assert str(behaviour.tree) == str(load_behaviour("champion_typed").tree)


def test_edit_table_takes_one_program_only(tmp_path):
    path = tmp_path / "genes.txt"
    tree = str(load_behaviour("champion_typed").tree)
    path.write_text(
        "# set: typed\n# context: stages\n"
        + "".join(
            f"gene {name}: {tree}\n"
            for name in ("normal", "favourable", "panic", "retreated", "search")
        )
    )
    with pytest.raises(ValueError, match="single program, not genes"):
        edit_table(load_behaviour(path), get_arena("paper"), 10)


def _stack_program(hit):
    """A stack-set searcher that turns left until it sees the enemy, then runs ``hit``."""
    search = "ADF1"
    for _ in range(8):
        search = f"IFGTZ(TURN_LEFT, {hit}, {search})"
    walk = (
        "IFGTZ(SUBTRACT(DISTANCE_TO_IWG, 1.5), MOVE_TO_IWG,"
        " DO_THREE(0, TURN_RIGHT, PUSH_TARGET_POSITION(1, 19), MOVE_TO_IWG))"
    )
    return f"RETURN(IF_I_CAN_SEE_IT({hit}, {search}), {walk}, 0.0, 0.0, 0.0)"


def test_the_stack_walk_up_shoots_an_unaware_enemy_from_the_next_cell(tmp_path):
    # Every stack edit parses as a stack-set number, and the whole walk-up does what
    # the typed set's does: an unseen first shot is fired from the next cell.
    pset = sets.get_pset("stack")
    for subtree in STACK_WALK_UP_EDITS.values():
        tree = parse_program(f"RETURN({subtree}, 0.0, 0.0, 0.0, 0.0)", pset)
        assert tree.height <= Rules().max_height
    arena = get_arena("paper")
    summaries = {}
    for label, hit in (
        ("shoot on sight", "SHOOT"),
        ("walk up", STACK_WALK_UP_EDITS["walk up, shoot when seen or close"]),
    ):
        path = tmp_path / f"{len(summaries)}.txt"
        path.write_text("# set: stack\n" + _stack_program(hit) + "\n")
        summaries[label] = engagements(load_behaviour(path), arena, seed=3, battles=200)
    far = summaries["shoot on sight"]["good first"]["distances"]
    near = summaries["walk up"]["good first"]["distances"]
    assert len(far) > 20 and len(near) > 20
    assert sum(far) / len(far) > 5.0
    assert max(near) < 1.5  # the Chebyshev distance stops it one cell away, diagonals too


def test_edit_table_picks_the_edits_of_the_behaviours_set():
    arena = get_arena("paper")
    rows = edit_table(load_behaviour("champion_stack"), arena, 50, seed=2)
    assert [row["label"] for row in rows] == ["unchanged", *STACK_WALK_UP_EDITS]
    assert EDITS_BY_SET["typed"] is WALK_UP_EDITS
    with pytest.raises(ValueError, match="no walk-up edits for the plain set"):
        edit_table(load_behaviour("wall_walker"), arena, 10)


def test_the_edits_script_saves_each_edited_program_as_a_behaviour_file(tmp_path):
    # What --save writes loads back as the row's program, the unchanged one first.
    script = os.path.join(ROOT, "experiments", "edits.py")
    command = [sys.executable, script, "champion_stack", "--battles", "20", "--json",
               str(tmp_path / "rows.json"), "--save", str(tmp_path / "edits")]  # fmt: skip
    done = subprocess.run(
        command, capture_output=True, text=True, env=dict(os.environ, PYTHONPATH=ROOT)
    )
    assert done.returncode == 0, done.stderr
    rows = json.loads((tmp_path / "rows.json").read_text())["rows"]
    assert len(rows) == 1 + len(STACK_WALK_UP_EDITS)
    original = load_behaviour("champion_stack")
    for k, row in enumerate(rows):
        saved = load_behaviour(str(tmp_path / "edits" / f"edit-{k}.txt"))
        assert saved.set_name == "stack" and str(saved.tree) == row["program"]
        assert len(saved.tree) == row["nodes"]
        assert row["label"] in saved.comments[0]
    assert rows[0]["program"] == str(original.tree)
