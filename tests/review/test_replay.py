"""Replays: GIF frames, PNG strips, ASCII frames and the ``replay`` command."""

import io

import pytest
from PIL import Image

from soldier_deap import rng
from soldier_deap.arena import get_arena
from soldier_deap.cli import main
from soldier_deap.engine.reference import play_reference
from soldier_deap.programs.files import load_behaviour
from soldier_deap.review.ascii import ascii_frame, play_ascii
from soldier_deap.review.battle_log import battle_log, find_battle, read_log
from soldier_deap.review.replay import check_steps, default_steps, save_gif, save_strip

FIRST = rng.TEST_FIRST_BATTLE


@pytest.fixture(scope="module")
def arena():
    return get_arena("paper")


@pytest.fixture(scope="module")
def events(arena):
    # scout's first test battle of seed 0: a loss at step 13, with shots and hits
    return battle_log(load_behaviour("scout"), arena, 0, FIRST)


def test_the_gif_has_one_frame_per_step_and_the_start(events, arena, tmp_path):
    path = tmp_path / "battle.gif"
    steps = events[-1]["step"]
    assert save_gif(path, events, arena) == steps + 1
    with Image.open(path) as gif:
        assert gif.n_frames == steps + 1 and gif.size == (480, 552)
    assert [p.name for p in tmp_path.iterdir()] == ["battle.gif"]


@pytest.mark.parametrize(
    ("steps", "size"), [([0, 5, 13], (1050, 425)), ([0, 1, 2, 3, 4], (1400, 850))]
)
def test_the_strip_has_one_panel_per_step(events, arena, tmp_path, steps, size):
    path = tmp_path / "strip.png"
    assert save_strip(path, events, steps, arena) == size
    with Image.open(path) as png:
        assert png.size == size


def test_strip_steps_must_be_in_the_battle(events):
    with pytest.raises(ValueError, match=r"ended at step 13: steps must be in 0..13, got 14, 20"):
        check_steps(events, [1, 14, 20])
    assert default_steps(events) == [0, 2, 4, 6, 7, 9, 11, 13]


def test_ascii_frames_show_the_soldiers_at_their_logged_cells(events, arena):
    for k, event in enumerate(events):
        lines = ascii_frame(events, k, arena.map).splitlines()
        (gx, gy), (bx, by) = event["good"][:2], event["bad"][:2]
        assert lines[gy][gx] == "G" and lines[by][bx] == "B"
        assert sum(line.count("G") for line in lines[:21]) == 1
        assert lines[0] == "#" * 21 and lines[21].startswith(f"step {k}/13")
    assert "LOSS at step 13" in lines[-1]
    out = io.StringIO()
    assert play_ascii(events, delay=0, out=out) == len(events)
    assert out.getvalue().count("\nstep ") == len(events)


def test_replay_picks_a_loss_the_reference_engine_confirms(tmp_path, capsys, arena):
    gif, log = tmp_path / "loss.gif", tmp_path / "loss.jsonl"
    assert main(["replay", "scout", "--seed", "3", "--pick", "first-loss", "--out", str(gif),
                 "--log", str(log)]) == 0  # fmt: skip
    scout = load_behaviour("scout")
    index, _ = find_battle(scout, arena, 3, "first-loss")
    printed = capsys.readouterr().out
    assert f"battle {index} " in printed and "the first loss of the test battles: loss" in printed
    events = read_log(log)
    assert events[0]["header"]["battle"] == index
    (record,) = play_reference(scout.tree, scout.pset(), arena, seed=3, battles=[index])
    assert record.loss and events[-1]["outcome"]["loss"]
    with Image.open(gif) as image:
        assert image.n_frames == record.steps + 1


def test_replay_draws_a_strip_and_plays_ascii(tmp_path, capsys):
    png = tmp_path / "strip.png"
    argv = ["replay", "scout", "--battle", str(FIRST), "--out", str(png), "--steps", "1,5,10"]
    assert main(argv + ["--ascii", "--delay", "0"]) == 0
    printed = capsys.readouterr().out
    assert "strip of steps 1,5,10 (1050x425)" in printed and "step 13/13" in printed
    with Image.open(png) as image:
        assert image.size == (1050, 425)


@pytest.mark.parametrize(
    ("extra", "message"),
    [
        (["--pick", "first-lose", "--out", "x.gif"], "unknown --pick 'first-lose'"),
        (["--out", "x.mp4"], "must end in .gif"),
        (["--out", "x.png", "--steps", "1,5,99"], "ended at step 13: steps must be in 0..13"),
        (["--out", "x.png", "--steps", "1,five"], "--steps takes step numbers"),
        (["--out", "x.gif", "--steps", "1"], "--steps chooses the panels of a PNG strip"),
        (["--ascii", "--delay", "-1"], "argument --delay: must be seconds in 0..60, got -1"),
        ([], "nothing to write"),
        (["--out", "no/such/folder/x.gif"], "no folder"),
    ],
)
def test_replay_reports_bad_input(extra, message, capsys, tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    which = [] if "--pick" in extra else ["--battle", str(FIRST)]
    assert main(["replay", "scout", *which, *extra]) == 2
    err = capsys.readouterr().err
    assert err.startswith(("soldier-deap: error: ", "soldier-deap replay: error: "))
    assert message in err and err.count("\n") == 1
    assert not list(tmp_path.iterdir())
