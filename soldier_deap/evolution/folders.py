"""Run folders: one run per folder, locked while it runs.

A run writes its files (:data:`RUN_FILES`) into one folder. :func:`claim`
makes sure the folder is the run's own before anything is written:

- a new run refuses a folder that holds another run's files, unless told to
  replace them (``--overwrite``, which removes them first, so old and new
  files never mix); without ``--out`` a run picks a fresh numbered folder
  (:func:`fresh_folder`) instead of reusing one;
- a resumed run writes into its checkpoint's own folder (the files there are
  its own); a resume into another ``--out`` is a new folder's first run;
- a lock (``run.lock``, an ``flock`` held while the run lives, so a killed
  run never leaves a stale lock) stops a second run on the same folder with a
  message naming the process that holds it;
- temporary files that killed processes left there are removed
  (:func:`soldier_deap.atomic.remove_stale_temporaries`).

The lock file itself stays in the folder (removing it would let two runs lock
two different files of one name). Where ``fcntl`` does not exist (Windows)
there is no lock. :func:`map_digest` is what a checkpoint keeps of its map, so
that a resume refuses a map file that changed.
"""

import hashlib
import os
import socket

from soldier_deap.atomic import remove_stale_temporaries

try:
    import fcntl
except ImportError:  # pragma: no cover - Windows: no locking
    fcntl = None

RUN_FILES = ("checkpoint.json", "log.jsonl", "best.txt", "test.json", "progress.png")
"""The files a run writes into its folder; any of them marks the folder as a run's."""

LOCK_NAME = "run.lock"

_HELD = {}  # real path of a folder -> the open lock file this process holds on it


class FolderError(ValueError):
    """A run folder that cannot be used; the message names the folder and what to do."""


def map_digest(game_map):
    """The SHA-256 of a map's normalized text: what a checkpoint keeps of its map."""
    return hashlib.sha256(game_map.text.encode("utf-8")).hexdigest()


def run_files(folder):
    """The names of the run files (:data:`RUN_FILES`) in ``folder`` (an empty log not counted)."""
    found = []
    for name in RUN_FILES:
        path = os.path.join(folder, name)
        if os.path.lexists(path):
            if name == "log.jsonl" and os.path.isfile(path) and os.path.getsize(path) == 0:
                continue  # a run killed before its first generation: nothing to lose
            found.append(name)
    return found


def fresh_folder(base):
    """``base`` if it holds no run's files, else the first free ``base-2``, ``base-3``, ..."""
    candidate, number = base, 1
    while os.path.exists(candidate) and (not os.path.isdir(candidate) or run_files(candidate)):
        number += 1
        candidate = f"{base}-{number}"
    return candidate


def _holder(handle):
    handle.seek(0)
    text = handle.read().strip()
    return text or "unknown"


def _in_use(folder, path, holder):
    return FolderError(
        f"{folder}: in use by another run ({holder}, lock file {path}); wait for it"
        " to end, or give another --out"
    )


def _check_not_in_use(folder):
    """Refuse a folder whose lock a live process holds, without writing anything."""
    path = os.path.join(folder, LOCK_NAME)
    if fcntl is None or os.path.realpath(folder) in _HELD or not os.path.isfile(path):
        return
    try:
        with open(path, encoding="utf-8") as handle:
            try:
                fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
            except BlockingIOError:
                raise _in_use(folder, path, _holder(handle)) from None
    except OSError:
        return  # cannot even read it: the lock taken next says what is wrong


def _lock(folder):
    real = os.path.realpath(folder)
    if real in _HELD:  # this process already holds it (an earlier run of a script)
        return real
    path = os.path.join(folder, LOCK_NAME)
    try:
        handle = open(path, "a+", encoding="utf-8")  # noqa: SIM115 - held while the run lives
    except OSError as error:
        raise FolderError(f"{folder}: cannot write in the run folder ({error.strerror})") from None
    if fcntl is not None:
        try:
            fcntl.flock(handle.fileno(), fcntl.LOCK_EX | fcntl.LOCK_NB)
        except BlockingIOError:
            holder = _holder(handle)
            handle.close()
            raise _in_use(folder, path, holder) from None
        except OSError:
            pass  # a file system without flock: run unlocked rather than not at all
    try:
        handle.seek(0)
        handle.truncate()
        handle.write(f"process {os.getpid()} on {socket.gethostname()}\n")
        handle.flush()
    except OSError as error:
        handle.close()
        raise FolderError(f"{folder}: cannot write in the run folder ({error.strerror})") from None
    _HELD[real] = handle
    return real


def claim(folder, resuming=False, overwrite=False):
    """Make ``folder`` this run's own: create it, lock it, check and tidy it; return a token.

    ``resuming``: the folder is the checkpoint's own, its run files are this
    run's. ``overwrite``: another run's files are removed instead of refused.
    Raises :class:`FolderError` for a path that is a file, a folder that
    cannot be written, one locked by another live run, or one holding another
    run's files. Pass the token to :func:`release` when the run ends (a
    process that dies releases its lock anyway).
    """
    if os.path.exists(folder) and not os.path.isdir(folder):
        raise FolderError(f"--out {folder}: a file, not a folder")
    if os.path.isdir(folder):  # before the lock: a refusal writes nothing
        _check_not_in_use(folder)
        _check_files(folder, resuming, overwrite)
    try:
        os.makedirs(folder, exist_ok=True)
    except OSError as error:
        raise FolderError(f"--out {folder}: cannot make the folder ({error.strerror})") from None
    token = _lock(folder)
    try:
        found = _check_files(folder, resuming, overwrite)  # again: a run may have just ended
        for name in found:
            try:
                os.unlink(os.path.join(folder, name))
            except OSError as error:
                raise FolderError(
                    f"{os.path.join(folder, name)}: cannot remove ({error.strerror})"
                ) from None
        remove_stale_temporaries(folder)
    except BaseException:
        release(token)
        raise
    return token


def _check_files(folder, resuming, overwrite):
    """The run files to remove first; refuses another run's, and read-only ones."""
    if resuming:
        for name in RUN_FILES:
            path = os.path.join(folder, name)
            if os.path.isfile(path) and not os.stat(path).st_mode & 0o222:
                raise FolderError(
                    f"{path}: read-only; the resumed run would replace it (make it writable,"
                    " or resume into another --out)"
                )
        return []
    found = run_files(folder)
    if found and not overwrite:
        raise FolderError(
            f"{folder}: holds another run's files ({', '.join(found)}); give another --out,"
            " --overwrite to replace them, or --resume its checkpoint"
        )
    return found


def release(token):
    """Release the lock :func:`claim` took (a no-op for a token already released)."""
    handle = _HELD.pop(token, None)
    if handle is not None:
        handle.close()  # closing the file releases the flock


def add_folder_arguments(parser):
    """Add ``--overwrite`` to a run's ``argparse`` parser (once)."""
    if "--overwrite" not in parser._option_string_actions:
        from soldier_deap.evolution.settings import option

        parser.add_argument(
            "--overwrite",
            action="store_true",
            **option("overwrite"),
            help="replace the files of another run in --out (else such a folder is refused)",
        )
    return parser
