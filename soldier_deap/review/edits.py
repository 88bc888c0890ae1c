"""What one hand-made edit would do to an evolved program: the landscape round a champion.

A champion of the search is a local optimum; this module asks how far it is
from a better one. :func:`replace_nodes` puts a subtree (``SHOOT`` ->
``IF(WE_SEE_EACH_OTHER, SHOOT, ...)``, say) in place of every node of a given
name wherever the height limit allows, and :func:`edit_table` tests the
program and each edited version on the same battles. ``docs/quality.md`` uses
it to show that the typed champion is one edit away from a soldier that walks
up to an enemy that does not see it, and that every part of that edit alone
makes it worse: a step the search would have to take all at once. The stack
set's walk-up (:data:`STACK_WALK_UP_EDITS`) is the same behaviour built from
47 nodes, since that set has no distance to the enemy and no turn
towards it.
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

# The stack set has no distance to the enemy and no turn towards it, so its walk-up is
# made of parts the typed set has as single nodes.  |d| is max(d, -d): a DO node of
# mode 0 runs its children in order and returns the largest value (RULES 7, table 2).
_ABS_DX = (
    "DO_TWO(0, SUBTRACT(RECALL_REGISTER(0), MY_X_POS), SUBTRACT(MY_X_POS, RECALL_REGISTER(0)))"
)
_ABS_DY = (
    "DO_TWO(0, SUBTRACT(RECALL_REGISTER(1), MY_Y_POS), SUBTRACT(MY_Y_POS, RECALL_REGISTER(1)))"
)
STACK_ENEMY_DISTANCE = f"DO_TWO(0, {_ABS_DX}, {_ABS_DY})"
"""Stack-set number: the Chebyshev distance to the enemy's last seen cell (``R0``, ``R1``)."""

# An enemy in sight lies within 67.5 degrees of the facing, so three facings (45 degrees
# apart) see it and the middle one points towards it.  Turning left until it is lost and
# then right twice ends on that middle facing from any of the three (a turn returns 1.0
# when the soldier sees the enemy after it).
_TWO_RIGHT = "ADD(TURN_RIGHT, TURN_RIGHT)"
STACK_FACE_ENEMY = (
    f"IFGTZ(TURN_LEFT, IFGTZ(TURN_LEFT, IFGTZ(TURN_LEFT, 0.0, {_TWO_RIGHT}), {_TWO_RIGHT}),"
    f" {_TWO_RIGHT})"
)
"""Stack-set number: turns an enemy in sight to the facing nearest its bearing."""

_STEP_IN = f"DO_TWO(0, {STACK_FACE_ENEMY}, MOVE_FORWARD)"
STACK_WALK_UP_EDITS = {
    "walk up, shoot when seen or close": (
        f"IF_WE_SEE_EACH_OTHER(SHOOT, IFGTZ(SUBTRACT({STACK_ENEMY_DISTANCE}, 1.5), {_STEP_IN},"
        " SHOOT))"
    ),
    "walk up, shoot when seen or within 3 cells": (
        f"IF_WE_SEE_EACH_OTHER(SHOOT, IFGTZ(SUBTRACT({STACK_ENEMY_DISTANCE}, 3.5), {_STEP_IN},"
        " SHOOT))"
    ),
    "part: walk up, shoot when seen (never when close)": (
        f"IF_WE_SEE_EACH_OTHER(SHOOT, {_STEP_IN})"
    ),
    "part: walk up, shoot when close (also when seen)": (
        f"IFGTZ(SUBTRACT({STACK_ENEMY_DISTANCE}, 1.5), {_STEP_IN}, SHOOT)"
    ),
    "part: face the enemy, then shoot": f"DO_TWO(0, {STACK_FACE_ENEMY}, SHOOT)",
    "walk up, shoot when seen or close; shoot when a wall is ahead": (
        f"IF_WE_SEE_EACH_OTHER(SHOOT, IFGTZ(SUBTRACT({STACK_ENEMY_DISTANCE}, 1.5),"
        f" DO_TWO(0, {STACK_FACE_ENEMY}, IFGTZ(DISTANCE_IN_DIRECTION(0), MOVE_FORWARD, SHOOT)),"
        " SHOOT))"
    ),
    "walk up by MOVE_TO_IWG to a cell pushed far ahead, shoot when seen or close": (
        f"IF_WE_SEE_EACH_OTHER(SHOOT, IFGTZ(SUBTRACT({STACK_ENEMY_DISTANCE}, 1.5),"
        f" DO_TWO(0, {STACK_FACE_ENEMY}, DO_TWO(0, PUSH_TARGET_POSITION(0, 19), MOVE_TO_IWG)),"
        " SHOOT))"
    ),
    "walk to a cell 5 ahead unseen, shoot when near it or seen": (
        "IF_WE_SEE_EACH_OTHER(SHOOT, IF_IWG_CLOSE(SHOOT, IFGTZ(DISTANCE_TO_IWG, MOVE_TO_IWG,"
        " DO_TWO(0, PUSH_TARGET_POSITION(0, 5), MOVE_TO_IWG))))"
    ),
    "hide when seen, unless I have hurt it": (
        "IF_WE_SEE_EACH_OTHER(IF_I_HAVE_HURT_IT(SHOOT, DO_TWO(0, PUSH_SAFE_POSITION,"
        " MOVE_TO_IWG)), SHOOT)"
    ),
    "hide when seen and hurt": (
        "IF_WE_SEE_EACH_OTHER(IF_I_AM_HURT(DO_TWO(0, PUSH_SAFE_POSITION, MOVE_TO_IWG), SHOOT),"
        " SHOOT)"
    ),
}
"""Label -> the stack-set subtree for each ``SHOOT``: the same walk-up and parts as
:data:`WALK_UP_EDITS`, stepping forward after facing the enemy (``MOVE_TO_IWG`` needs
a cell, and the stack set cannot push the enemy's); the same walk-up shooting when a
wall is ahead, or stepping by ``MOVE_TO_IWG`` to a cell pushed far along the facing
(round walls); then two short ways round the missing distance: a walk of a few cells
towards a cell pushed ahead (``IWG``), and hiding from a fight in which the enemy sees
the soldier (``PUSH_SAFE_POSITION``)."""

EDITS_BY_SET = {"typed": WALK_UP_EDITS, "stack": STACK_WALK_UP_EDITS}
"""Primitive set name -> its walk-up edits (the plain set has no DO node to take a maximum)."""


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


def edit_table(behaviour, arena, battles, seed=0, edits=None, name="SHOOT"):
    """Test a one-program ``behaviour`` and its edits on the same test battles.

    Args:
        behaviour: A loaded one-program behaviour (``programs.files.Behaviour``).
        arena: The map's ``Arena``.
        battles: Test battles each (indices from ``rng.TEST_FIRST_BATTLE``).
        seed: The test seed.
        edits: ``{label: subtree text}``, each put in place of every ``name`` node
            (default: the walk-up edits of the behaviour's set, :data:`EDITS_BY_SET`).
        name: The node the edits replace.

    Returns:
        A list of dicts, the unchanged program first: ``label``, ``replaced``
        (nodes replaced), ``nodes`` (program size), ``rates``
        (:func:`soldier_deap.scores.rates` of its tally) and ``program`` (the
        edited tree's text, a behaviour file's program line).
    """
    if behaviour.context is not None:
        raise ValueError(f"{behaviour.source}: edit_table takes a single program, not genes")
    if edits is None:
        try:
            edits = EDITS_BY_SET[behaviour.set_name]
        except KeyError:
            known = ", ".join(sorted(EDITS_BY_SET))
            raise ValueError(
                f"{behaviour.source}: no walk-up edits for the {behaviour.set_name} set"
                f" (sets with edits: {known})"
            ) from None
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
            {
                "label": label,
                "replaced": count,
                "nodes": len(tree),
                "rates": scores.rates(tally),
                "program": str(tree),
            }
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
