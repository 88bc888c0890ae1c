from soldier_deap.arena import get_arena
from soldier_deap.cli import main
from soldier_deap.engine.play import play
from soldier_deap.programs.files import load_behaviour

DEAD_BRANCH = "IFXGT(20, DO_TWO(0, SHOOT, SHOOT), IF_I_CAN_SEE_IT(SHOOT, MOVE_FORWARD))"
ROOMS = f"""# set: stack
# context: rooms
gene B: RETURN({DEAD_BRANCH}, 0.0, 0.0, 0.0, 0.0)
gene A: RETURN(IF_I_CAN_SEE_IT(SHOOT, DO_TWO(0, TURN_LEFT, MOVE_FORWARD)), ADF1, 0.0, 0.0, 0.0)
gene C: RETURN(SHOOT, 0.0, 0.0, 0.0, 0.0)
gene D: RETURN(TURN_LEFT, 0.0, 0.0, 0.0, 0.0)
"""


def test_show_prints_the_behaviour_file_text(capsys):
    assert main(["show", "scout"]) == 0
    out = capsys.readouterr().out
    assert out.splitlines()[-1] == str(load_behaviour("scout").tree)


def test_show_listing_with_hit_counts(capsys):
    assert main(["show", "scout", "--listing", "--battles", "300"]) == 0
    out = capsys.readouterr().out
    assert "main:" in out and "ADF1 body:" in out and "never" in out


def test_show_simplify_writes_a_behaviour_that_plays_the_same_battles(tmp_path, capsys):
    source = tmp_path / "rooms.txt"
    source.write_text(ROOMS)
    lean = tmp_path / "lean.txt"
    picture = tmp_path / "tree.png"
    args = ["show", str(source), "--battles", "400", "--introns", "--simplify", str(lean)]
    assert main([*args, "--tree", str(picture)]) == 0
    out = capsys.readouterr().out
    assert "never evaluated: " in out  # the dead branch of IFXGT(20, ...) is reported
    assert all((tmp_path / f"tree-gene{i}.png").exists() for i in range(1, 5))
    arena = get_arena()
    before, after = load_behaviour(source), load_behaviour(lean)
    assert len(after.trees[0]) < len(before.trees[0])
    from soldier_deap.rng import TEST_FIRST_BATTLE

    def battles(behaviour):
        trees, selector = behaviour.for_arena(arena)
        return play(trees, arena, battles=400, pset=behaviour.pset(), selector=selector,
                    first_battle=TEST_FIRST_BATTLE)  # fmt: skip

    assert battles(before).equal_battles(battles(after)) == []


def test_show_introns_without_battles_is_a_clear_error(capsys):
    assert main(["show", "scout", "--introns"]) == 2
    assert "need hit counts: --battles N" in capsys.readouterr().err


def test_plot_draws_a_run_log_and_gene_usage(tmp_path, capsys):
    import json

    from PIL import Image

    log = tmp_path / "log.jsonl"
    entry = {
        "gen": 0,
        "fitness": {"avg": [1.0, 0.2], "max": [1.0, 0.4]},
        "size": {"avg": 30.0},
        "best": {"success": 0.1, "perfect": 0.0, "found": 0.4, "killed": 0.1, "size": 30},
    }
    log.write_text("\n".join(json.dumps(dict(entry, gen=g)) for g in range(3)) + "\n")
    assert main(["plot", str(tmp_path), "--out", str(tmp_path / "run.png")]) == 0
    source = tmp_path / "rooms.txt"
    source.write_text(ROOMS)
    assert main(["plot", str(source), "--out", str(tmp_path / "use.png"), "--battles", "20"]) == 0
    for name in ("run.png", "use.png"):
        with Image.open(tmp_path / name) as image:
            assert image.size[0] > 300
    log.write_text("not json\n")
    assert main(["plot", str(log), "--out", str(tmp_path / "x.png")]) == 2
    assert "log.jsonl:1: not a log line" in capsys.readouterr().err


def test_plot_of_a_missing_source_names_what_plot_takes(tmp_path, capsys):
    missing = str(tmp_path / "runs" / "stack-9")
    assert main(["plot", missing, "--out", str(tmp_path / "x.png")]) != 0
    err = capsys.readouterr().err
    assert f"no run folder, run log or behaviour file {missing!r}" in err
    assert not (tmp_path / "x.png").exists()
