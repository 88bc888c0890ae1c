import os

import pytest

from soldier_deap.arena import get_arena
from soldier_deap.genes import ContextSpec, Gene
from soldier_deap.programs import sets
from soldier_deap.programs.files import (
    BehaviourFileError,
    behaviour_text,
    example_names,
    format_behaviour,
    format_genes,
    load_behaviour,
    parse_behaviour,
    save_behaviour,
)
from soldier_deap.programs.parse import ProgramSyntaxError, parse_program

SHOOT = "RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0)"
TURN = "RETURN(TURN_LEFT, 0.0, 0.0, 0.0, 0.0)"


def test_every_shipped_example_loads_and_names_its_set():
    assert {"idle", "scout", "turn_and_shoot", "typed_scout", "wall_walker"} <= set(example_names())
    for name in example_names():
        behaviour = load_behaviour(name)
        assert behaviour.set_name in sets.PRIMITIVE_SETS
        assert behaviour.context is None and len(behaviour.trees) == 1


def test_single_program_file_round_trips(tmp_path):
    pset = sets.get_pset("typed")
    tree = parse_program("RETURN(IF(I_CAN_SEE_IT, SHOOT, NOTHING), 0.0, 0.0, 0.0, 0.0)", pset)
    path = tmp_path / "b.txt"
    save_behaviour(path, tree, "typed", ["a comment"])
    loaded = load_behaviour(path)
    assert loaded.set_name == "typed" and str(loaded.tree) == str(tree)
    assert loaded.comments == ["a comment"]
    assert path.read_text() == format_behaviour(tree, "typed", ["a comment"])


def test_set_is_detected_without_a_set_line():
    assert parse_behaviour(SHOOT).set_name == "stack"
    typed = parse_behaviour("RETURN(NOTHING, 0.0, 0.0, 0.0, 0.0)")
    assert typed.set_name == "typed"


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("# only a comment\n", "no program line"),
        (f"{SHOOT}\n{SHOOT}\n", "b.txt:2: a second program line"),
        ("# set: stacks\n" + SHOOT, "b.txt:1: unknown primitive set 'stacks'"),
        (f"gene 1 2: {SHOOT}\n", "b.txt:1: a gene line needs a '# context:' line"),
        (f"# context: nearest xyz\ngene 1 2: {SHOOT}\n", "b.txt:1: nearest contexts need a space"),
        (f"# context: nearest xy\ngene 1: {SHOOT}\n", "b.txt:2: a xy context point is 2 finite"),
        (f"# context: nearest xy\ngene 1 x: {SHOOT}\n", "b.txt:2: a context point is 2 numbers"),
        (f"# context: nearest xy\ngene 1 nan: {SHOOT}\n", "b.txt:2: a xy context point is 2"),
        (f"# context: stages\ngene calm: {SHOOT}\n", "b.txt:2: unknown stage 'calm'"),
        (f"# context: rooms\ngene ab: {SHOOT}\n", "b.txt:2: 'ab' is not a room letter"),
        (f"# context: rooms\ngene A: {SHOOT}\n{SHOOT}\n", "b.txt:3: expected 'gene CONTEXT"),
    ],
)
def test_bad_files_name_the_file_and_line(text, message):
    with pytest.raises(BehaviourFileError, match=message):
        parse_behaviour(text, source="b.txt")


def test_a_bad_program_in_a_gene_names_its_line():
    text = f"# set: stack\n# context: stages\ngene normal: {SHOOT}\ngene panic: RETURN(FOO, 0.0)\n"
    with pytest.raises(ProgramSyntaxError) as info:
        parse_behaviour(text, source="g.txt")
    assert str(info.value).startswith("g.txt:4:20: unknown node 'FOO'")


def test_nearest_point_genes_round_trip_and_build_their_selector():
    pset = sets.get_pset("stack")
    genes = [
        Gene([4.0, 6.5], parse_program(SHOOT, pset)),
        Gene([15, 12], parse_program(TURN, pset)),
    ]
    spec = ContextSpec("nearest", "xy")
    text = format_genes(genes, "stack", spec, comments=["two genes"])
    loaded = parse_behaviour(text)
    assert loaded.context == spec and loaded.genes == genes
    trees, selector = loaded.for_arena(get_arena())
    assert [str(t) for t in trees] == [SHOOT, TURN]
    assert selector.points.tolist() == [[4.0, 6.5], [15.0, 12.0]]


@pytest.mark.parametrize("space", ["xy", "generic"])
def test_points_moved_by_evolution_round_trip_through_a_file(space):
    # the bounds of the spaces are numpy arrays: moved points must still be written as numbers
    import random

    import numpy as np

    from soldier_deap.genes import midpoint, nudge, random_point

    pset, spec, rng = sets.get_pset("stack"), ContextSpec("nearest", space), random.Random(3)
    a, b = random_point(spec, rng), random_point(spec, rng)
    points = [a, midpoint(a, b, spec, rng), nudge(a, spec, rng, step=0.3)]
    points.append([np.float64(v) for v in points[2]])  # numpy numbers, as a user may pass
    genes = [Gene(p, parse_program(SHOOT, pset)) for p in points]
    text = format_genes(genes, "stack", spec)
    assert "np." not in text
    loaded = parse_behaviour(text)
    assert [g.point for g in loaded.genes] == [[float(v) for v in p] for p in points]
    assert all(type(v) is float for p in points[:3] for v in p)


def test_room_genes_are_put_in_the_selectors_order_and_must_match_the_map():
    text = "# context: rooms\n" + "".join(
        f"gene {letter}: RETURN(MY_X_POS, {i}.0, 0.0, 0.0, 0.0)\n"
        for i, letter in enumerate("DBCA")
    )
    behaviour = parse_behaviour(text, source="r.txt")
    trees, selector = behaviour.for_arena(get_arena("paper"))
    assert [str(t).split(", ")[1] for t in trees] == ["3.0", "1.0", "2.0", "0.0"]  # A B C D
    assert selector.genes == 4
    with pytest.raises(BehaviourFileError, match="r.txt: genes for D B C A, but map 'bunker'"):
        behaviour.for_arena(get_arena("bunker"))


def test_stage_genes_need_one_gene_per_stage():
    text = f"# context: stages\ngene normal: {SHOOT}\ngene search: {TURN}\n"
    with pytest.raises(BehaviourFileError, match="genes for normal search"):
        parse_behaviour(text, source="s.txt").for_arena(get_arena())


def test_missing_file_lists_the_examples():
    listed = "shipped examples by name: champion_sneaker, champion_stack, champion_stalker,"
    with pytest.raises(FileNotFoundError, match=listed):
        load_behaviour("no/such/file.txt")


def test_a_byte_order_mark_and_a_set_line_comment_are_read_as_meant(tmp_path):
    path = tmp_path / "b.txt"
    path.write_bytes(f"\ufeff# set: typed  # why typed\n{SHOOT}\n".encode())
    behaviour = load_behaviour(path)
    assert behaviour.set_name == "typed" and str(behaviour.tree) == SHOOT
    assert parse_behaviour(f"{SHOOT}\n").set_name == "stack"  # the default it was read as


def test_a_set_line_of_two_words_is_refused_not_taken_for_a_comment():
    with pytest.raises(BehaviourFileError, match=r"^f:1: a set line is '# set: NAME'"):
        parse_behaviour(f"# set: typed stack\n{SHOOT}\n", "f")


@pytest.mark.parametrize("separator", ["\v", "\f", "\x85", "\u2028", "\x1c"])
def test_only_line_feeds_end_lines_so_line_numbers_are_the_editors(separator):
    behaviour = parse_behaviour(f"# a comment{separator}with a break\n{SHOOT}\n", "f")
    assert len(behaviour.comments) == 1 and str(behaviour.tree) == SHOOT
    with pytest.raises(ProgramSyntaxError, match=r"^f:3:8: unknown node 'BOGUS'"):
        parse_behaviour(f"# set: stack\n# a{separator}b\nRETURN(BOGUS)\n", "f")


def test_a_number_of_thousands_of_digits_is_refused_with_its_place():
    line = f"RETURN(DO_THREE({'1' * 5000}, SHOOT, SHOOT, SHOOT), 0.0, 0.0, 0.0, 0.0)"
    with pytest.raises(ProgramSyntaxError, match=r"^f:2:17: number 1{24}\.\.\. \(5000 char"):
        parse_behaviour(f"# set: stack\n{line}\n", "f")
    with pytest.raises(ProgramSyntaxError, match="longer than 40 characters"):
        parse_behaviour(f"RETURN({'9' * 4000}.5, 0.0, 0.0, 0.0, 0.0)\n", "f")


@pytest.mark.parametrize("kind", ["folder", "fifo"])
def test_a_behaviour_path_that_is_not_a_regular_file_is_refused_at_once(kind, tmp_path):
    path = tmp_path / "x"
    os.mkdir(path) if kind == "folder" else os.mkfifo(path)
    what = "is a folder" if kind == "folder" else "not a regular file"
    with pytest.raises(BehaviourFileError, match=f"^{path}: {what}"):
        load_behaviour(path)


def test_a_loaded_behaviour_is_written_back_as_it_was_read():
    rooms = "# two rooms\n# context: rooms\n" + f"gene A: {SHOOT}\ngene B: {TURN}\n"
    nearest = format_genes(
        [Gene([4.0, 6.5], parse_program(SHOOT, sets.get_pset("stack")))],
        "stack",
        ContextSpec("nearest", "xy"),
        comments=["one point"],
    )
    loaded = [load_behaviour(name) for name in example_names()]
    loaded += [parse_behaviour(rooms), parse_behaviour(nearest)]
    for behaviour in loaded:
        again = parse_behaviour(behaviour_text(behaviour))
        assert (again.set_name, again.comments, again.context, again.contexts_) == (
            behaviour.set_name,
            behaviour.comments,
            behaviour.context,
            behaviour.contexts_,
        )
        assert [str(t) for t in again.trees] == [str(t) for t in behaviour.trees]
        assert parse_behaviour(behaviour_text(behaviour, comments=False)).comments == []
