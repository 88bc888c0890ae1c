"""The bad-input corpus: each case, the exact one-line error it gives, and nothing changed on disk.

Every case runs the ``soldier-deap`` command in-process in a folder prepared
by :func:`corpus` and checks: the exit status (2), that stderr is exactly the
expected line (no traceback, no usage text), and that the folder's files
(names, kinds, sizes, contents) are the same after as before.
"""

import hashlib
import os
import shutil

import pytest

from soldier_deap import cli

SCOUT = os.path.join(os.path.dirname(cli.__file__), "examples", "scout.txt")
PAPER = os.path.join(os.path.dirname(cli.__file__), "arena", "maps", "paper.txt")
TINY = ["--population", "4", "--generations", "1", "--battles", "2", "--quiet"]
U64 = str(2**64)


@pytest.fixture
def corpus(tmp_path, monkeypatch):
    monkeypatch.chdir(tmp_path)
    os.mkdir("adir")
    os.mkfifo("fifo")
    os.mkfifo("fifo.jsonl")
    os.symlink("loop", "loop")
    with open("afile", "w") as handle:
        handle.write("not a folder\n")
    scout = open(SCOUT, encoding="utf-8").read()
    with open("long.txt", "w", encoding="utf-8") as handle:
        handle.write(scout.replace("(1, 19)", f"({'1' * 5000}, 19)"))
    with open("setline.txt", "w", encoding="utf-8") as handle:
        handle.write(scout.replace("# set: stack", "# set: stack typed"))
    os.mkdir("taken")
    for name in ("checkpoint.json", "log.jsonl", "best.txt"):
        with open(os.path.join("taken", name), "w") as handle:
            handle.write("{}\n")
    with open("damaged.json", "w") as handle:
        handle.write('{"format": "soldier-deap-checkpoint", "version": 1')
    shutil.copy(PAPER, "paper.txt")
    with open("latin1.txt", "wb") as handle:
        handle.write("été\n".encode("latin-1"))
    return tmp_path


def snapshot(root):
    """What is on disk under ``root``: each entry's kind, size and content digest."""
    seen = {}
    for folder, dirs, files in os.walk(root):
        for name in dirs + files:
            path = os.path.join(folder, name)
            info = os.lstat(path)
            kind = info.st_mode >> 12
            digest = None
            if os.path.isfile(path) and not os.path.islink(path):
                with open(path, "rb") as handle:
                    digest = hashlib.sha256(handle.read()).hexdigest()
            seen[os.path.relpath(path, root)] = (kind, info.st_size, digest)
    return seen


# (argv, the exact stderr line)
CASES = {
    "behaviour is a folder": (
        ["show", "adir"],
        "soldier-deap: error: adir: is a folder, not a behaviour file",
    ),
    "behaviour is a FIFO (no hang)": (
        ["show", "fifo"],
        "soldier-deap: error: fifo: not a regular file (a device, FIFO or socket)",
    ),
    "behaviour is /dev/urandom (no hang)": (
        ["test", "/dev/urandom", "--battles", "10"],
        "soldier-deap: error: /dev/urandom: not a regular file (a device, FIFO or socket)",
    ),
    "behaviour is a symlink loop": (
        ["show", "loop"],
        "soldier-deap: error: loop: cannot read the behaviour file: Too many levels of symbolic"
        " links",
    ),
    "behaviour missing": (
        ["show", "nothere.txt"],
        "soldier-deap: error: no behaviour file 'nothere.txt' (shipped examples by name:"
        " champion_sneaker, champion_stack, champion_stalker, champion_stealth,"
        " champion_three_maps, champion_typed, champion_walker, idle, scout, stealth_plan,"
        " turn_and_shoot, typed_scout, typed_sneaker, typed_stalker, wall_walker)",
    ),
    "5000-digit parameter": (
        ["show", "long.txt"],
        "soldier-deap: error: long.txt:4:310: number 111111111111111111111111..."
        " (5000 characters) is longer than 40 characters",
    ),
    "set line with two names": (
        ["show", "setline.txt"],
        "soldier-deap: error: setline.txt:3: a set line is '# set: NAME' (plain, stack or"
        " typed), found '# set: stack typed'",
    ),
    "map is a folder": (
        ["test", "scout", "--map", "adir/", "--battles", "10"],
        "soldier-deap: error: adir/: is a folder, not a map file",
    ),
    "map is a FIFO": (
        ["test", "scout", "--map", "./fifo", "--battles", "10"],
        "soldier-deap: error: ./fifo: not a regular file (a device, FIFO or socket)",
    ),
    "unknown map": (
        ["test", "scout", "--map", "nosuchmap"],
        "soldier-deap: error: nosuchmap: unknown map 'nosuchmap': not a shipped map"
        " (bunker, corridors, paper) nor a file",
    ),
    "seed of 2**64 (would wrap to 0)": (
        ["test", "scout", "--seed", U64],
        "soldier-deap test: error: argument --seed: must be in 0..2**64-1 (64 bits),"
        f" got {U64} (see --help)",
    ),
    "negative seed": (
        ["test", "scout", "--seed", "-1"],
        "soldier-deap test: error: argument --seed: must be in 0..2**64-1 (64 bits),"
        " got -1 (see --help)",
    ),
    "a 5000-digit seed": (
        ["test", "scout", "--seed", "9" * 5000],
        "soldier-deap test: error: argument --seed: expected an integer of at most 30 digits,"
        " got 5000 digits (see --help)",
    ),
    "test --battles 2**63": (
        ["test", "scout", "--battles", str(2**63)],
        "soldier-deap test: error: argument --battles: must be an integer in 1..1000000000,"
        f" got {2**63} (see --help)",
    ),
    "test --battles 0": (
        ["test", "scout", "--battles", "0"],
        "soldier-deap test: error: argument --battles: must be an integer in 1..1000000000,"
        " got 0 (see --help)",
    ),
    "show --battles 2**64": (
        ["show", "scout", "--battles", U64],
        "soldier-deap show: error: argument --battles: must be an integer in 0..10000000,"
        f" got {U64} (see --help)",
    ),
    "show --simplify into a folder": (
        ["show", "scout", "--battles", "5", "--simplify", "adir"],
        "soldier-deap: error: --simplify adir: a folder, not a file to write",
    ),
    "replay --battle 2**64": (
        ["replay", "scout", "--battle", U64, "--ascii"],
        "soldier-deap replay: error: argument --battle: must be in 0..2**64-1 (64 bits),"
        f" got {U64} (see --help)",
    ),
    "replay --delay inf": (
        ["replay", "scout", "--ascii", "--delay", "inf"],
        "soldier-deap replay: error: argument --delay: must be seconds in 0..60, got inf"
        " (see --help)",
    ),
    "replay --delay nan": (
        ["replay", "scout", "--ascii", "--delay", "nan"],
        "soldier-deap replay: error: argument --delay: must be seconds in 0..60, got nan"
        " (see --help)",
    ),
    "replay --log into a folder": (
        ["replay", "scout", "--log", "adir"],
        "soldier-deap: error: --log adir: a folder, not a file to write",
    ),
    "plot a folder without a log": (
        ["plot", "adir", "--out", "p.png"],
        "soldier-deap: error: no run log 'adir/log.jsonl'",
    ),
    "plot a FIFO as a run log (no hang)": (
        ["plot", "fifo.jsonl", "--out", "p.png"],
        "soldier-deap: error: fifo.jsonl: not a regular file (a device, FIFO or socket)",
    ),
    "plot to a folder": (
        ["plot", "taken", "--out", "adir/x.png/"],
        "soldier-deap: error: --out must name a .png file, got 'adir/x.png/'",
    ),
    "maps: a folder": (
        ["maps", "adir/"],
        "soldier-deap: error: adir/: is a folder, not a map file",
    ),
    "map is a symlink loop": (
        ["test", "scout", "--map", "./loop"],
        "soldier-deap: error: ./loop: cannot read the map file: Too many levels of symbolic links",
    ),
    "map file not UTF-8": (
        ["test", "scout", "--map", "latin1.txt"],
        "soldier-deap: error: latin1.txt: not UTF-8 text (invalid continuation byte at byte 0)",
    ),
    "behaviour file not UTF-8": (
        ["show", "latin1.txt"],
        "soldier-deap: error: latin1.txt: not a UTF-8 text file ('utf-8' codec can't decode"
        " byte 0xe9 in position 0: invalid continuation byte)",
    ),
    "resume /dev/urandom (no hang)": (
        ["evolve", *TINY, "--resume", "/dev/urandom"],
        "soldier-deap: error: /dev/urandom: not a regular file (a device, FIFO or socket)",
    ),
    "unknown option": (
        ["test", "scout", "--bogus"],
        "soldier-deap: error: unrecognized arguments: --bogus (see --help)",
    ),
    "evolve --population 1": (
        ["evolve", *TINY, "--population", "1", "--out", "new"],
        "soldier-deap: error: --population must be in 2..1000000, got 1",
    ),
    "evolve --population 10**7": (
        ["evolve", *TINY, "--population", str(10**7), "--out", "new"],
        "soldier-deap: error: --population must be in 2..1000000, got 10000000",
    ),
    "evolve --validation-battles 2**40": (
        ["evolve", *TINY, "--validation-battles", str(2**40), "--out", "new"],
        "soldier-deap: error: --validation-battles must be in 0..1000000, got 1099511627776",
    ),
    "evolve --test-battles 2**64": (
        ["evolve", *TINY, "--test-battles", U64, "--out", "new"],
        f"soldier-deap: error: --test-battles must be in 0..1000000000, got {U64}",
    ),
    "evolve --battles 10**9": (
        ["evolve", *TINY, "--battles", str(10**9), "--out", "new"],
        "soldier-deap: error: --battles must be in 1..100000, got 1000000000",
    ),
    "evolve --seed 2**64": (
        ["evolve", *TINY, "--seed", U64, "--out", "new"],
        f"soldier-deap: error: --seed must be in 0..2**64-1, got {U64}",
    ),
    "evolve --minutes inf": (
        ["evolve", *TINY, "--minutes", "inf", "--out", "new"],
        "soldier-deap evolve: error: argument --minutes: must be a positive number of minutes,"
        " got inf (see --help)",
    ),
    "evolve --checkpoint-share 0": (
        ["evolve", *TINY, "--checkpoint-share", "0", "--out", "new"],
        "soldier-deap evolve: error: argument --checkpoint-share: must be a share in (0, 1],"
        " got 0 (see --help)",
    ),
    "evolve --out is a file": (
        ["evolve", *TINY, "--out", "afile"],
        "soldier-deap: error: --out afile: a file, not a folder",
    ),
    "evolve into another run's folder": (
        ["evolve", *TINY, "--out", "taken"],
        "soldier-deap: error: taken: holds another run's files (checkpoint.json, log.jsonl,"
        " best.txt); give another --out, --overwrite to replace them, or --resume its"
        " checkpoint",
    ),
    "evolve with an unknown map": (
        ["evolve", *TINY, "--map", "nosuchmap", "--out", "new"],
        "soldier-deap: error: nosuchmap: unknown map 'nosuchmap': not a shipped map"
        " (bunker, corridors, paper) nor a file",
    ),
    "resume a folder": (
        ["evolve", *TINY, "--resume", "adir", "--out", "new"],
        "soldier-deap: error: adir: is a folder, not a checkpoint",
    ),
    "resume a missing checkpoint (no --out folder made)": (
        ["evolve", *TINY, "--resume", "missing.json", "--out", "new"],
        "soldier-deap: error: missing.json: no such checkpoint file",
    ),
    "resume a FIFO": (
        ["evolve", *TINY, "--resume", "fifo"],
        "soldier-deap: error: fifo: not a regular file (a device, FIFO or socket)",
    ),
    "resume a damaged checkpoint": (
        ["evolve", *TINY, "--resume", "damaged.json"],
        "soldier-deap: error: damaged.json: not a checkpoint (damaged JSON: Expecting ','"
        " delimiter: line 1 column 51 (char 50))",
    ),
}


@pytest.mark.parametrize("name", list(CASES))
def test_bad_input_gives_one_line_and_changes_nothing(name, corpus, capsys):
    argv, expected = CASES[name]
    before = snapshot(corpus)
    status = cli.main(argv)
    captured = capsys.readouterr()
    assert (status, captured.err) == (2, expected + "\n")
    assert snapshot(corpus) == before
