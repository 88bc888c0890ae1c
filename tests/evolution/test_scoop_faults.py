"""Experiment scripts fail loudly, also under SCOOP, and a lost SCOOP worker loses no run."""

import json
import os
import re
import signal
import subprocess
import sys
import time

from soldier_deap.evolution.checkpoint import read_checkpoint

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
SCRIPT = os.path.join(ROOT, "experiments", "stack_gp.py")
SCOOP = [sys.executable, "-m", "scoop", "-n", "2"]
RUN = ["--population", "60", "--battles", "20", "--seed", "4", "--test-battles", "0", "--quiet"]


def script(*argv, scoop=False, cwd, env=None, **options):
    command = [*(SCOOP if scoop else [sys.executable]), SCRIPT, *argv]
    env = dict(os.environ, PYTHONPATH=ROOT, **(env or {}))
    return subprocess.Popen(command, cwd=cwd, env=env, text=True, **options)


def finished(proc, timeout=300):
    out, err = proc.communicate(timeout=timeout)
    return proc.returncode, out or "", err or ""


def test_a_script_error_is_one_line_with_status_2(tmp_path):
    pipes = dict(stdout=subprocess.PIPE, stderr=subprocess.PIPE)
    status, out, err = finished(script("--map", "nosuchmap", cwd=tmp_path, **pipes))
    assert (status, out) == (2, "")
    assert err == (
        "stack_gp.py: error: nosuchmap: unknown map 'nosuchmap': not a shipped map"
        " (bunker, corridors, paper) nor a file\n"
    )
    status, _, err = finished(script("--population", "x", cwd=tmp_path, **pipes))
    assert status == 2 and err.count("\n") == 1 and "argument --population" in err


def test_under_scoop_an_error_is_one_line_and_the_status_is_not_0(tmp_path):
    proc = script("--population", "1", scoop=True, cwd=tmp_path,
                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT)  # fmt: skip
    status, out, _ = finished(proc)
    assert status != 0
    assert "stack_gp.py: error: --population must be in 2..1000000, got 1\n" in out
    assert "Traceback" not in out and os.listdir(tmp_path) == []


def _wait_for(checkpoint, generation, proc):
    for _ in range(2000):
        if checkpoint.exists() and read_checkpoint(checkpoint)["generation"] >= generation:
            return
        assert proc.poll() is None, "the run ended early"
        time.sleep(0.05)
    raise AssertionError("no checkpoint")


def _scoop_workers(session):
    found = []
    for pid in filter(str.isdigit, os.listdir("/proc")):
        try:
            with open(f"/proc/{pid}/cmdline", "rb") as handle:
                words = handle.read().split(b"\0")
            if b"scoop.bootstrap.__main__" in words and os.getsid(int(pid)) == session:
                found.append((int(pid), b"--origin" in words))
        except OSError:
            continue
    return found


def _our_frames(out):
    """Traceback lines of this project's code (not SCOOP's, nor the venv's) in ``out``."""
    ours = (f'File "{ROOT}/soldier_deap/', f'File "{ROOT}/experiments/')
    return [line for line in out.splitlines() if line.strip().startswith(ours)]


def _no_scoop_process_left(session):
    for _ in range(100):  # the root may outlive SCOOP's launcher by a moment
        if not _scoop_workers(session):
            return
        time.sleep(0.1)
    left = _scoop_workers(session)
    for pid, _ in left:
        os.kill(pid, signal.SIGKILL)
    assert not left, "SCOOP processes left running"


def test_a_killed_scoop_worker_costs_time_not_the_run(tmp_path):
    # the root plays the lost tasks, then every later generation, itself: the same run
    generations = ["--generations", "12"]
    straight = script(*RUN, *generations, "--out", "straight", cwd=tmp_path)
    proc = script(*RUN, *generations, "--out", "s", scoop=True, cwd=tmp_path,
                  env={"SOLDIER_DEAP_SCOOP_STALL": "4"}, stdout=subprocess.PIPE,
                  stderr=subprocess.STDOUT, start_new_session=True)  # fmt: skip
    checkpoint = tmp_path / "s" / "checkpoint.json"
    try:
        _wait_for(checkpoint, 2, proc)
        victim = next(pid for pid, origin in _scoop_workers(proc.pid) if not origin)
        os.kill(victim, signal.SIGKILL)
        killed = time.monotonic()
        status, out, _ = finished(proc, timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert time.monotonic() - killed < 60
    _no_scoop_process_left(proc.pid)
    # SCOOP's broker may print its own "ZMQError: Host unreachable" traceback: none of ours
    assert not _our_frames(out), out[-4000:]
    assert status == 0, out[-4000:]
    # SCOOP may resend the task to the live root within the stall time; else the root says
    # it played the lost ones
    # it played the lost ones, having seen the killed worker end (or after the stall time)
    lost = re.search(
        r"SCOOP: \d+ evaluation tasks lost, (a SCOOP worker on this host ended|no result for"
        r" 4 s \(a worker lost\?\)): this process plays them",
        out,
    )
    assert lost or "evaluation tasks" not in out, out[-4000:]
    assert finished(straight)[0] == 0
    ends = [read_checkpoint(tmp_path / f / "checkpoint.json") for f in ("straight", "s")]
    assert ends[0]["generation"] == ends[1]["generation"] == 12
    assert ends[0]["hall_of_fame"] == ends[1]["hall_of_fame"]
    assert ends[0]["population"] == ends[1]["population"]


def test_ctrl_c_under_scoop_saves_the_run_as_without_scoop(tmp_path):
    proc = script(*RUN, "--generations", "100000", "--out", "c", scoop=True, cwd=tmp_path,
                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                  start_new_session=True)  # fmt: skip
    checkpoint = tmp_path / "c" / "checkpoint.json"
    try:
        _wait_for(checkpoint, 2, proc)
        os.killpg(proc.pid, signal.SIGINT)  # what a terminal's Ctrl-C does
        _, out, _ = finished(proc, timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    _no_scoop_process_left(proc.pid)
    assert "interrupted: the run is saved in c/checkpoint.json" in out
    assert not _our_frames(out), out[-4000:]  # no traceback through our code
    saved = read_checkpoint(checkpoint)
    assert saved["logbook"][-1]["gen"] == saved["generation"] - 1
    assert (tmp_path / "c" / "best.txt").exists()
    log = (tmp_path / "c" / "log.jsonl").read_text().splitlines()
    assert [json.loads(line)["gen"] for line in log] == list(range(saved["generation"]))


def test_base_gp_reports_errors_as_the_other_scripts(tmp_path):
    command = [sys.executable, os.path.join(ROOT, "experiments", "base_gp.py"), "--population"]
    env = dict(os.environ, PYTHONPATH=ROOT)
    done = subprocess.run([*command, "1"], cwd=tmp_path, env=env, capture_output=True, text=True)
    assert done.returncode == 2
    assert done.stderr == "base_gp.py: error: --population must be in 2..1000000, got 1\n"
    assert os.listdir(tmp_path) == []


def test_ctrl_c_with_a_process_pool_saves_quietly_with_status_130(tmp_path):
    proc = script(*RUN, "--generations", "100000", "--workers", "2", "--out", "p", cwd=tmp_path,
                  stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                  start_new_session=True)  # fmt: skip
    checkpoint = tmp_path / "p" / "checkpoint.json"
    try:
        _wait_for(checkpoint, 2, proc)
        os.killpg(proc.pid, signal.SIGINT)
        status, out, _ = finished(proc, timeout=120)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert status == 130
    assert out == "interrupted: the run is saved in p/checkpoint.json; continue with --resume\n"
    assert read_checkpoint(checkpoint)["generation"] >= 2
