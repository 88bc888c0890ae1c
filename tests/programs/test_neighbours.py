"""The guard edits round a program (programs.neighbours): what they list, and what they build."""

import pytest
from deap import gp

from soldier_deap.programs import neighbours, sets
from soldier_deap.programs.files import load_behaviour
from soldier_deap.programs.parse import parse_program
from soldier_deap.review.edits import WALK_UP_EDITS
from soldier_deap.rules import Rules


def _height(nodes):
    return gp.PrimitiveTree(nodes).height


@pytest.mark.parametrize("set_name", sorted(sets.PRIMITIVE_SETS))
def test_trees_of_lists_distinct_well_typed_trees_within_the_size(set_name):
    pset = sets.get_pset(set_name)
    for type_ in {pset.main_type, sets.Number}:
        trees = neighbours.trees_of(pset, type_, 3)
        texts = [str(gp.PrimitiveTree(t)) for t in trees]
        assert len(set(texts)) == len(texts), "a tree listed twice"
        assert [len(t) for t in trees] == sorted(len(t) for t in trees), "smallest first"
        for nodes in trees:
            assert nodes[0].ret is type_ and len(nodes) <= 3
            assert not any(n.name == sets.CONSTANT or n.name in sets.ADF_NAMES for n in nodes)
            # each is a whole tree: its arities close exactly at its end
            open_slots = 1
            for n in nodes:
                open_slots += n.arity - 1
            assert open_slots == 0
        # every terminal of the type is there, once
        names = {t.name for t in pset.terminals[type_] if not isinstance(t, type)}
        names -= {sets.CONSTANT, *sets.ADF_NAMES}
        assert {t[0].name for t in trees if len(t) == 1} == names


def test_pure_conditions_take_no_number():
    pset = sets.get_pset("typed")
    pure = neighbours.trees_of(pset, sets.Bool, 4, pure=True)
    every = neighbours.trees_of(pset, sets.Bool, 4)
    assert len(pure) < len(every)
    assert not any(sets.Number in n.args for t in pure for n in t if hasattr(n, "args"))
    assert any(n.name == "GTZ" for t in every for n in t)


def test_every_guard_holds_the_leaf_once_in_a_slot_of_its_type():
    pset = sets.get_pset("typed")
    shoot = next(t for t in pset.terminals[sets.Action] if t.name == "SHOOT")
    guards = neighbours.guards(pset, sets.Action)
    assert len(guards) > 1000
    for p, slot, parts in guards[::97]:
        assert p.ret is sets.Action and p.args[slot] is sets.Action and parts[slot] is None
        nodes = neighbours.guarded(shoot, (p, slot, parts))
        text = str(gp.PrimitiveTree(nodes))
        tree = parse_program(f"RETURN({text}, 0.0, 0.0, 0.0, 0.0)", pset)
        assert str(tree[tree.searchSubtree(1)][0].name) == p.name
        assert sum(n is shoot for n in nodes) >= 1


def test_the_typed_champion_is_one_listed_edit_from_the_hand_made_walk_up():
    # docs/quality.md's edit table: this edit of every SHOOT wins 72% where the
    # champion wins 66%; the neighbourhood must contain it, built the same way
    behaviour = load_behaviour("champion_typed")
    pset = behaviour.pset()
    edits = neighbours.leaf_edits(behaviour.tree, pset, leaf_type=pset.main_type)
    wanted = WALK_UP_EDITS["walk up, shoot when seen or close"]
    found = [new for leaf, nodes, new in edits if str(gp.PrimitiveTree(nodes)) == wanted]
    assert len(found) == 1
    assert {leaf for leaf, _, _ in edits} == {
        n.name for n in behaviour.tree if n.ret is sets.Action and n.arity == 0
    }
    for _, _, new in edits[::501]:
        assert new.height <= Rules().max_height and len(new) <= Rules().max_nodes
        assert str(parse_program(str(new), pset)) == str(new)


def test_replace_leaves_keeps_leaves_too_deep_for_the_replacement():
    behaviour = load_behaviour("champion_typed")
    pset = behaviour.pset()
    tree = behaviour.tree
    deep = WALK_UP_EDITS["walk up, shoot when seen or within 5 cells"]
    wrapped = parse_program(f"RETURN({deep}, 0.0, 0.0, 0.0, 0.0)", pset)
    nodes = list(wrapped[wrapped.searchSubtree(1)])
    shoots = sum(n.name == "SHOOT" for n in tree)
    new, count = neighbours.replace_leaves(tree, "SHOOT", nodes)
    assert 0 < count < shoots  # the champion reaches the height limit
    assert len(new) == len(tree) + (len(nodes) - 1) * count
    assert new.height <= Rules().max_height
    tall, every = neighbours.replace_leaves(tree, "SHOOT", nodes, Rules(max_height=40))
    assert every == shoots and tall.height > Rules().max_height
    same, none = neighbours.replace_leaves(tree, "UNDO_MOVE", nodes)
    assert none == 0 and str(same) == str(tree)


def test_constants_are_never_edited_by_name():
    pset = sets.get_pset("stack")
    tree = parse_program(
        "RETURN(IFGTZ(3.5, SHOOT, 7.25), MOVE_FORWARD, TURN_LEFT, 1.0, SHOOT)", pset
    )
    edits = neighbours.leaf_edits(tree, pset)
    assert {leaf for leaf, _, _ in edits} == {"SHOOT", "MOVE_FORWARD", "TURN_LEFT"}
    assert all(_height(nodes) <= 2 for _, nodes, _ in edits)
