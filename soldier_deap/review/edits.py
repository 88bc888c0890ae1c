"""What one hand-made edit would do to an evolved program: the landscape round a champion.

A champion of the search is a local optimum; this module asks how far it is
from a better one. :func:`replace_nodes` puts a subtree (``SHOOT`` ->
``IF(WE_SEE_EACH_OTHER, SHOOT, ...)``, say) in place of every node of a given
name wherever the height limit allows, and :func:`edit_table` tests the
program and each edited version on the same battles. ``docs/quality.md`` uses
it to show that the typed champion is one edit away from a soldier that walks
up to an enemy that does not see it, and that every part of that edit alone
makes it worse: a step the search would have to take all at once.
"""

import dataclasses

from soldier_deap import scores
from soldier_deap.programs.neighbours import replace_leaves
from soldier_deap.programs.parse import parse_program
from soldier_deap.review.testing import test_behaviour
from soldier_deap.rules import DEFAULT_RULES

WALK_UP_EDITS = {
    "walk up, shoot when seen or close": (
        "IF(OR(WE_SEE_EACH_OTHER, CLOSE(ENEMY_POSITION)), SHOOT, MOVE_TO(ENEMY_POSITION))"
    ),
    "walk up, shoot when seen or within 5 cells": (
        "IF(WE_SEE_EACH_OTHER, SHOOT, IF(GTZ(SUBTRACT(DISTANCE_TO(ENEMY_POSITION), 5.0)),"
        " MOVE_TO(ENEMY_POSITION), SHOOT))"
    ),
    "part: walk up, shoot when seen (never when close)": (
        "IF(WE_SEE_EACH_OTHER, SHOOT, MOVE_TO(ENEMY_POSITION))"
    ),
    "part: walk up, shoot when close (also when seen)": (
        "IF(CLOSE(ENEMY_POSITION), SHOOT, MOVE_TO(ENEMY_POSITION))"
    ),
    "part: walk up to 8 cells (also when seen)": (
        "IF(GTZ(SUBTRACT(DISTANCE_TO(ENEMY_POSITION), 8.0)), MOVE_TO(ENEMY_POSITION), SHOOT)"
    ),
}
"""Label -> the typed-set subtree that replaces each ``SHOOT`` (the walk-up and its parts)."""


def replace_nodes(tree, name, subtree, pset, rules=DEFAULT_RULES):
    """Return ``(new tree, count)``: ``tree`` with each node ``name`` replaced by ``subtree``.

    Args:
        tree: A ``gp.PrimitiveTree`` whose nodes called ``name`` are terminals.
        name: The node name to replace (e.g. ``"SHOOT"``).
        subtree: The text of one subtree of ``pset`` of the same type.
        pset: The primitive set of both.
        rules: Its height limit: a node whose replacement would pass it is kept.

    Raises:
        ValueError: If ``name`` has children or the subtree's type differs.
    """
    wrapped = parse_program(f"RETURN({subtree}, 0.0, 0.0, 0.0, 0.0)", pset, rules)
    new = list(wrapped[wrapped.searchSubtree(1)])
    for node in tree:
        if node.name != name:
            continue
        if node.arity:
            raise ValueError(f"replace_nodes: {name} has children; only leaves are replaced")
        if new[0].ret is not node.ret:
            raise ValueError(f"replace_nodes: {subtree!r} is not of {name}'s type")
    return replace_leaves(tree, name, new, rules)


def edit_table(behaviour, arena, battles, seed=0, edits=WALK_UP_EDITS, name="SHOOT"):
    """Test a one-program ``behaviour`` and its edits on the same test battles.

    Args:
        behaviour: A loaded one-program behaviour (``programs.files.Behaviour``).
        arena: The map's ``Arena``.
        battles: Test battles each (indices from ``rng.TEST_FIRST_BATTLE``).
        seed: The test seed.
        edits: ``{label: subtree text}``, each put in place of every ``name`` node.
        name: The node the edits replace.

    Returns:
        A list of dicts, the unchanged program first: ``label``, ``replaced``
        (nodes replaced), ``nodes`` (program size) and ``rates``
        (:func:`soldier_deap.scores.rates` of its tally).
    """
    if behaviour.context is not None:
        raise ValueError(f"{behaviour.source}: edit_table takes a single program, not genes")
    pset = behaviour.pset()
    rows = [("unchanged", behaviour.tree, 0)]
    for label, subtree in edits.items():
        tree, count = replace_nodes(behaviour.tree, name, subtree, pset)
        rows.append((label, tree, count))
    out = []
    for label, tree, count in rows:
        edited = dataclasses.replace(behaviour, trees=[tree])
        tally = test_behaviour(edited, arena, battles, seed, bar=False)
        out.append(
            {"label": label, "replaced": count, "nodes": len(tree), "rates": scores.rates(tally)}
        )
    return out


def format_edit_table(rows):
    """The rows of :func:`edit_table` as a Markdown table (rates in percent)."""
    lines = [
        "| edit of every SHOOT | replaced | nodes | success | perfect | found | killed |",
        "|---|---|---|---|---|---|---|",
    ]
    for row in rows:
        r = row["rates"]
        cells = " | ".join(
            f"{100 * r[k]['rate']:.1f}" for k in ("success", "perfect", "found", "killed")
        )
        lines.append(f"| {row['label']} | {row['replaced']} | {row['nodes']} | {cells} |")
    return "\n".join(lines) + "\n"
