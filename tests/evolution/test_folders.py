"""Run folders: one run per folder, the lock, resumes into their own folder, budgets, leftovers."""

import json
import os
import random
import shutil
import signal
import subprocess
import sys
import time

import pytest

from soldier_deap import cli
from soldier_deap.atomic import remove_stale_temporaries, write_text
from soldier_deap.evolution import folders
from soldier_deap.evolution.checkpoint import read_checkpoint

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
MAPS = os.path.join(ROOT, "soldier_deap", "arena", "maps")
TINY = ["--population", "6", "--battles", "4", "--seed", "3", "--quiet"]
TINY += ["--test-battles", "0", "--validation-battles", "0"]


def evolve(*argv):
    return cli.main(["evolve", *TINY, *argv])


def dead_pid():
    done = subprocess.run([sys.executable, "-c", "import os; print(os.getpid())"],
                          capture_output=True, text=True, check=True)  # fmt: skip
    return int(done.stdout)


@pytest.fixture
def here(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    return tmp_path


def test_a_second_run_is_refused_and_overwrite_starts_clean(here, capsys):
    assert evolve("--generations", "1", "--out", "a") == 0
    write_text(here / "a" / "test.json", '{"old": true}')
    first = read_checkpoint(here / "a" / "checkpoint.json")
    assert evolve("--generations", "1", "--seed", "4", "--out", "a") == 2
    assert "a: holds another run's files" in capsys.readouterr().err
    assert read_checkpoint(here / "a" / "checkpoint.json") == first
    assert evolve("--generations", "1", "--seed", "4", "--out", "a", "--overwrite") == 0
    assert read_checkpoint(here / "a" / "checkpoint.json")["meta"]["seed"] == 4
    assert not (here / "a" / "test.json").read_text().startswith('{"old"')


def test_without_out_each_run_gets_a_fresh_numbered_folder(here):
    assert evolve("--generations", "1") == 0
    assert evolve("--generations", "1") == 0
    names = sorted(os.listdir(here / "runs"))
    assert len(names) == 2 and names[1] == names[0] + "-2"
    assert read_checkpoint(here / "runs" / names[0] / "checkpoint.json")["generation"] == 1


def test_a_resume_writes_into_the_checkpoints_own_folder(here):
    assert evolve("--generations", "1", "--out", "a") == 0
    assert evolve("--generations", "2", "--resume", "a/checkpoint.json") == 0
    assert read_checkpoint(here / "a" / "checkpoint.json")["generation"] == 2
    assert not (here / "runs").exists()
    log = (here / "a" / "log.jsonl").read_text().splitlines()
    assert [json.loads(line)["gen"] for line in log] == [0, 1]


def test_a_resume_refuses_a_changed_map_and_writes_nothing(here, capsys):
    shutil.copy(os.path.join(MAPS, "paper.txt"), here / "m.txt")
    assert evolve("--generations", "1", "--map", "m.txt", "--out", "a") == 0
    shutil.copy(os.path.join(MAPS, "bunker.txt"), here / "m.txt")
    before = {p: p.read_bytes() for p in (here / "a").iterdir()}
    assert evolve("--generations", "2", "--map", "m.txt", "--resume", "a/checkpoint.json") == 2
    err = capsys.readouterr().err
    assert "a/checkpoint.json: the map 'm.txt' is not the one the run started on" in err
    assert {p: p.read_bytes() for p in (here / "a").iterdir()} == before


def test_a_resume_honours_the_first_sessions_minutes(here):
    # 1e-9 minutes (60 ns): the deadline passes during the first generation of each session
    assert evolve("--generations", "5", "--minutes", "1e-9", "--out", "a") == 0
    first = read_checkpoint(here / "a" / "checkpoint.json")
    assert first["generation"] == 1 and first["meta"]["minutes"] == 1e-9
    # no --minutes: the run's own budget, already spent, so one generation more, not four
    assert evolve("--generations", "5", "--resume", "a/checkpoint.json") == 0
    resumed = read_checkpoint(here / "a" / "checkpoint.json")
    assert resumed["generation"] == 2 and resumed["elapsed"] > first["elapsed"]


def test_a_read_only_checkpoint_is_refused_before_any_work(here, capsys):
    assert evolve("--generations", "1", "--out", "a") == 0
    checkpoint = here / "a" / "checkpoint.json"
    os.chmod(checkpoint, 0o444)
    before = checkpoint.read_bytes()
    assert evolve("--generations", "2", "--resume", "a/checkpoint.json") == 2
    assert "a/checkpoint.json: read-only; the resumed run would replace it" in (
        capsys.readouterr().err
    )
    assert checkpoint.read_bytes() == before
    with pytest.raises(PermissionError, match="read-only file, not replaced"):
        write_text(checkpoint, "{}")
    assert checkpoint.read_bytes() == before and os.listdir(here / "a").count("run.lock") == 1


def test_the_lock_names_the_other_process_and_dies_with_it(tmp_path):
    holder = subprocess.Popen(
        [sys.executable, "-c", "import sys; from soldier_deap.evolution import folders;"
         f" folders.claim({str(tmp_path / 'f')!r}); print('held', flush=True); sys.stdin.read()"],
        stdin=subprocess.PIPE, stdout=subprocess.PIPE, text=True, cwd=ROOT,
    )  # fmt: skip
    try:
        assert holder.stdout.readline() == "held\n"
        (tmp_path / "f" / "best.txt").write_text("the running run's\n")
        lock = (tmp_path / "f" / "run.lock").read_text()
        for resuming in (False, True):  # named, not "holds another run's files"
            with pytest.raises(
                folders.FolderError, match=f"in use by another run .process {holder.pid} "
            ):
                folders.claim(str(tmp_path / "f"), resuming)
        assert (tmp_path / "f" / "run.lock").read_text() == lock
    finally:
        holder.kill()  # like kill -9: the kernel releases the flock
        holder.wait()
    token = folders.claim(str(tmp_path / "f"), resuming=True)  # free again
    folders.release(token)


def test_stale_temporary_files_go_and_live_ones_stay(tmp_path):
    dead, alive = dead_pid(), os.getpid()
    for name in (f"checkpoint.json.tmp{dead}", f"progress.png.tmp{dead}.png",
                 f"log.jsonl.tmp{alive}", "notes.tmp"):  # fmt: skip
        (tmp_path / name).write_text("x")
    assert remove_stale_temporaries(tmp_path) == [
        f"checkpoint.json.tmp{dead}",
        f"progress.png.tmp{dead}.png",
    ]
    assert sorted(os.listdir(tmp_path)) == sorted([f"log.jsonl.tmp{alive}", "notes.tmp"])


def test_a_failed_write_leaves_no_temporary_file(tmp_path, monkeypatch):
    target = tmp_path / "c.json"
    target.write_text("old")

    def fail(source, destination):
        raise OSError(28, "No space left on device", source)  # names the temporary file

    monkeypatch.setattr(os, "replace", fail)
    with pytest.raises(OSError, match="No space left") as raised:
        write_text(target, "new")
    assert raised.value.filename == str(target)  # the message names the file meant
    assert os.listdir(tmp_path) == ["c.json"] and target.read_text() == "old"


def test_kill_9_leaves_a_loadable_checkpoint_and_the_next_start_tidies(tmp_path):
    script = os.path.join(ROOT, "experiments", "stack_gp.py")
    argv = [sys.executable, script, "--population", "40", "--generations", "100000"]
    argv += ["--battles", "10", "--seed", "2", "--test-battles", "0", "--quiet", "--out", "k"]
    env = dict(os.environ, PYTHONPATH=ROOT)
    proc = subprocess.Popen(argv, cwd=tmp_path, env=env)
    checkpoint = tmp_path / "k" / "checkpoint.json"
    try:
        for _ in range(3000):
            if checkpoint.exists() and read_checkpoint(checkpoint)["generation"] >= 2:
                break
            time.sleep(0.05)
        time.sleep(random.Random().uniform(0, 0.3))  # anywhere in a generation or a write
    finally:
        proc.send_signal(signal.SIGKILL)
        proc.wait()
    killed = read_checkpoint(checkpoint)  # whole, whenever the kill landed
    # what a kill in the middle of a write leaves
    (tmp_path / "k" / f"checkpoint.json.tmp{proc.pid}").write_text('{"half')
    generation = killed["generation"] + 1
    resume = argv[:5] + [str(generation)] + argv[6:] + ["--resume", "k/checkpoint.json"]
    done = subprocess.run(resume, cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 0, done.stderr
    assert read_checkpoint(checkpoint)["generation"] == generation
    assert [n for n in os.listdir(tmp_path / "k") if ".tmp" in n] == []
