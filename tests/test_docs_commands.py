"""Every command of the README and of docs/ runs as written, at a tiny budget.

The commands are read from the fenced blocks of the pages (lines that start
with ``python``, ``soldier-deap`` or their ``.venv/bin/`` forms; of a ``&&``
chain, its last command). Each page's commands run in order in a fresh folder,
so a page's later commands find what its earlier ones wrote (a run, then its
resume). Only the budget is changed (:func:`tiny`): one or two generations of
ten soldiers, a few hundred battles, one seed of a study, no SCOOP (tested
elsewhere); every option and file name stays as the page gives it.
"""

import glob
import os
import re
import shlex
import shutil
import subprocess
import sys

import pytest

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
PAGES = ["README.md", *sorted(os.path.relpath(p, ROOT) for p in glob.glob(f"{ROOT}/docs/*.md"))]
COMMAND = re.compile(r"^(\.venv/bin/)?(python3?|soldier-deap)\s")
SKIPPED = ("-m pytest", "benchmarks/")  # the suite itself; benchmarks take minutes
PLACEHOLDER = re.compile(r"\b[A-Z]{4,}\b|\[--")  # soldier-deap replay BEHAVIOUR [--map M]

EVOLVING = ("evolve", "_gp.py", "cgp_", "custom_script.py")
TINY_RUN = {"--population": "10", "--battles": "8", "--test-battles": "200"}
TINY_STUDY = {**TINY_RUN, "--generations": "1"}
MAX_TEST_BATTLES = 500


def commands(page):
    """``[(line number, argv)]`` of the commands in ``page``'s fenced blocks."""
    found, fenced = [], False
    with open(os.path.join(ROOT, page), encoding="utf-8") as handle:
        for number, line in enumerate(handle, 1):
            if line.startswith("```"):
                fenced = not fenced
                continue
            text = line.strip().split("&&")[-1].strip()
            if not fenced or not COMMAND.match(text) or "error:" in text:
                continue
            if any(s in text for s in SKIPPED) or PLACEHOLDER.search(text):
                continue
            found.append((number, shlex.split(text, comments=True)))
    return found


def _set(argv, option, value):
    if option in argv:
        argv[argv.index(option) + 1] = value
    else:
        argv += [option, value]


def _drop(argv, option, values=1):
    if option in argv:
        i = argv.index(option)
        del argv[i : i + 1 + values]


def _keep_first(argv, option):
    # --seeds 1 2 3 -> --seeds 1
    if option in argv:
        i = argv.index(option) + 2
        while i < len(argv) and not argv[i].startswith("--"):
            del argv[i]


def tiny(argv):
    """The command ``argv`` at a tiny budget, as a list for ``subprocess``."""
    argv = list(argv)
    program = os.path.basename(argv.pop(0))
    if program.startswith("python"):
        if argv[:2] == ["-m", "scoop"]:
            del argv[:2]
            _drop(argv, "-n")
        head = [sys.executable, os.path.join(ROOT, argv.pop(0))]
    else:
        head = [sys.executable, "-m", "soldier_deap.cli"]
    script = os.path.basename(head[-1])
    if script == "quality.py":
        for option, value in TINY_STUDY.items():
            _set(argv, option, value)
        _drop(argv, "--minutes")
        _keep_first(argv, "--seeds")
        _keep_first(argv, "--configs")
    elif script == "paper_tables.py":
        if "--report-only" not in argv:
            for option, value in TINY_STUDY.items():
                _set(argv, option, value)
            _set(argv, "--runs", "1")
            _drop(argv, "--minutes")
        _set(argv, "--docs", "docs")  # the report in this folder, not the project's docs/
    elif script == "custom_script.py":
        _set(argv, "--population", "10")
        _set(argv, "--generations", "1")
    elif any(word in script or word in argv[:1] for word in EVOLVING):
        for option, value in TINY_RUN.items():
            _set(argv, option, value)
        _set(argv, "--validation-battles", "50")
        _drop(argv, "--minutes")
        _set(argv, "--generations", "2" if "--resume" in argv else "1")
    elif script in ("shot_first.py", "first_sight.py"):  # reference-engine battles
        _set(argv, "--battles", "50")
    elif script == "edits.py":  # test battles of a program and its edits
        _set(argv, "--battles", str(MAX_TEST_BATTLES))
    elif script == "polish.py":  # a race of every guard edit, then test battles
        _set(argv, "--battles", "1")
        _set(argv, "--test-battles", str(MAX_TEST_BATTLES))
    elif argv[:1] in (["test"], ["show"], ["replay"]):
        battles = int(argv[argv.index("--battles") + 1]) if "--battles" in argv else 400_000
        # test's default is 400,000 battles: capped; show plays none unless asked, and a
        # show command the page writes without --battles must run as written
        if argv[0] == "test" or (argv[0] == "show" and "--battles" in argv):
            _set(argv, "--battles", str(min(battles, MAX_TEST_BATTLES)))
        if "--engagements" in argv:  # battles replayed by the reference engine
            _set(argv, "--engagements", "50")
    return head + argv


@pytest.fixture(scope="module")
def made(tmp_path_factory):
    """A folder with what the pages' commands refer to before making it themselves."""
    home = tmp_path_factory.mktemp("made")
    env = dict(os.environ, PYTHONPATH=ROOT)
    for argv in (
        ["soldier-deap", "evolve", "--out", "runs/first"],
        ["python", "experiments/cgp_spatial.py", "--out", "runs/cgp-1"],
    ):
        done = subprocess.run(tiny(argv), cwd=home, env=env, capture_output=True, text=True)
        assert done.returncode == 0, done.stderr
    shutil.copy(home / "runs" / "first" / "best.txt", home / "best.txt")
    (home / "docs").mkdir()
    return home


def test_the_pages_have_commands():
    found = {page: commands(page) for page in PAGES}
    assert len(found["README.md"]) >= 10 and len(found["docs/guide.md"]) >= 10
    # the README's main command, the last of its && chain
    assert commands("README.md")[0][1][:3] == [".venv/bin/soldier-deap", "evolve", "--minutes"]


def test_tiny_keeps_every_option_but_the_budget():
    argv = shlex.split(
        "python -m scoop experiments/quality.py --configs a b --seeds 1 2 --minutes 15"
    )
    assert tiny(argv)[1:] == [
        os.path.join(ROOT, "experiments/quality.py"), "--configs", "a", "--seeds", "1",
        "--population", "10", "--battles", "8", "--test-battles", "200", "--generations", "1",
    ]  # fmt: skip
    resumed = tiny(["python", "experiments/stack_gp.py", "--resume", "r/checkpoint.json"])
    assert resumed[2:4] == ["--resume", "r/checkpoint.json"] and resumed[-2:] == [
        "--generations",
        "2",
    ]


@pytest.mark.parametrize("page", [p for p in PAGES if commands(p)])
def test_every_command_of_the_page_runs(page, made, tmp_path):
    home = tmp_path / "home"
    shutil.copytree(made, home)
    for _, argv in commands(page):  # a page that makes a folder itself starts without it
        if "--out" in argv and "--resume" not in argv:
            shutil.rmtree(home / argv[argv.index("--out") + 1], ignore_errors=True)
    env = dict(os.environ, PYTHONPATH=ROOT, MPLBACKEND="Agg")
    for number, argv in commands(page):
        cmd = tiny(argv)
        done = subprocess.run(cmd, cwd=home, env=env, capture_output=True, text=True, timeout=600)
        assert done.returncode == 0, (
            f"{page}:{number}: {shlex.join(argv)}\nran as: {shlex.join(cmd)}\n{done.stderr[-3000:]}"
        )
