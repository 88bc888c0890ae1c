"""Safe file access: atomic writes, checked reads, leftover temporary files.

Every file the package writes (behaviours, checkpoints, logs, reports,
figures) goes through here, so a crash or a Ctrl-C mid-write leaves the old
file whole, never a half-written one. A write goes to ``PATH.tmpPID`` (the
writer's process id) in the same folder, then is renamed over ``PATH``; the
temporary file is removed on every failure, and one left by a process that
was killed (``kill -9``) is removed by :func:`remove_stale_temporaries`,
which a run calls on its folder when it starts. A file without write
permission (``chmod 0444``) is not replaced: the rename would ignore the
permission, so :func:`write_text` refuses instead.

Reads of user files go through :func:`read_input`, which refuses what is
not a regular file (a folder, a FIFO, a device such as ``/dev/urandom``)
before reading it, so such a path gives a one-line error, never a hang.
"""

import errno
import json
import math
import os
import re
import stat

_TEMPORARY = re.compile(r"^(?P<name>.+)\.tmp(?P<pid>\d+)(?P<ext>\.[A-Za-z0-9]+)?$")

MAX_INPUT_BYTES = 64 * 2**20
"""The largest file :func:`read_input` reads by default (64 MiB): far above any
behaviour, map or log file, so a larger one is a mistake, refused up front."""


class InputFileError(ValueError):
    """A file that cannot be read or written; the message names it and the reason."""


def os_error_message(error):
    """One line for an ``OSError``: ``"FILE: reason"`` (the file name first, when known)."""
    reason = error.strerror or str(error)
    if error.filename is not None:
        return f"{os.fsdecode(error.filename)}: {reason}"
    return reason


def _temporary(path, suffix=""):
    # The same folder, so os.replace is a rename on one file system; the suffix
    # keeps the extension that tells matplotlib which format to write.
    return f"{path}.tmp{os.getpid()}{suffix}"


def _check_replaceable(path):
    # os.replace ignores the target's permissions: a file made read-only on
    # purpose would be replaced silently. Refuse it, naming it.
    # The mode bits, not os.access: root may write anything, yet 0444 still says "keep it".
    try:
        mode = os.stat(path).st_mode
    except OSError:
        return
    if stat.S_ISDIR(mode):
        raise IsADirectoryError(errno.EISDIR, "is a folder, not a file", path)
    if not mode & 0o222:
        raise PermissionError(errno.EACCES, "read-only file, not replaced", path)


def _discard(tmp):
    try:
        os.unlink(tmp)
    except OSError:
        pass


def write_text(path, text, fsync=False):
    """Write the string ``text`` to ``path`` atomically; ``fsync`` forces it to disk first.

    Raises ``PermissionError`` for a read-only ``path`` (left as it is) and
    ``IsADirectoryError`` for a folder; on any failure the temporary file is removed.
    """
    path = os.fspath(path)
    _check_replaceable(path)
    tmp = _temporary(path)
    try:
        with open(tmp, "w", encoding="utf-8") as handle:
            handle.write(text)
            if fsync:
                handle.flush()
                os.fsync(handle.fileno())
        os.replace(tmp, path)
    except OSError as error:  # a full disk, a read-only folder: name the file meant
        _discard(tmp)
        raise _about(error, path) from None
    except BaseException:  # Ctrl-C included: never leave the temporary file behind
        _discard(tmp)
        raise


def _about(error, path):
    """The same ``OSError``, naming ``path`` (not the temporary file) when it named a file."""
    if error.errno is None or error.filename is None:
        return error
    return type(error)(error.errno, error.strerror, path)


def to_strict_json(data):
    """Return ``data`` with its non-finite floats written as strings: strict JSON.

    They become ``"NaN"``, ``"Infinity"`` and ``"-Infinity"`` (the form of
    Protocol Buffers' JSON mapping); :func:`from_strict_json` turns them back.
    """
    if isinstance(data, float) and not math.isfinite(data):
        return "NaN" if data != data else ("Infinity" if data > 0 else "-Infinity")
    if isinstance(data, dict):
        return {k: to_strict_json(v) for k, v in data.items()}
    if isinstance(data, (list, tuple)):
        return [to_strict_json(v) for v in data]
    return data


_NON_FINITE = {"NaN": math.nan, "Infinity": math.inf, "-Infinity": -math.inf}


def from_strict_json(data):
    """Undo :func:`to_strict_json`: its three strings become floats again.

    Every NaN read is the same object, :data:`math.nan`, so two values read
    compare equal in lists and dicts (which compare items by identity first).
    """
    if isinstance(data, str):
        return _NON_FINITE.get(data, data)
    if isinstance(data, dict):
        return {k: from_strict_json(v) for k, v in data.items()}
    if isinstance(data, list):
        return [from_strict_json(v) for v in data]
    return data


def dumps(data, **options):
    """``json.dumps`` of strict JSON: non-finite floats as :func:`to_strict_json` writes them."""
    return json.dumps(to_strict_json(data), allow_nan=False, **options)


def write_json(path, data, indent=2):
    """Write ``data`` (JSON-ready) to ``path`` atomically, as strict JSON (see :func:`dumps`)."""
    write_text(path, dumps(data, indent=indent))


def save_figure(fig, path, **savefig):
    """Save a matplotlib figure to ``path`` atomically (``savefig`` keywords passed on)."""
    path = os.fspath(path)
    _check_replaceable(path)
    tmp = _temporary(path, os.path.splitext(path)[1])
    try:
        fig.savefig(tmp, **savefig)
        os.replace(tmp, path)
    except OSError as error:
        _discard(tmp)
        raise _about(error, path) from None
    except BaseException:
        _discard(tmp)
        raise


def _alive(pid):
    if pid == os.getpid():
        return True
    try:
        os.kill(pid, 0)
    except ProcessLookupError:
        return False
    except (PermissionError, OverflowError, OSError):
        return True  # another user's process (or a number we cannot ask about): keep its file
    return True


def remove_stale_temporaries(folder):
    """Remove the temporary files (``NAME.tmpPID[.ext]``) that dead processes left in ``folder``.

    A file whose process still runs (this one included) is kept: it may be
    being written. Returns the names removed.
    """
    removed = []
    try:
        names = os.listdir(folder)
    except OSError:
        return removed
    for name in sorted(names):
        match = _TEMPORARY.match(name)
        if match is None or _alive(int(match.group("pid"))):
            continue
        try:
            os.unlink(os.path.join(folder, name))
            removed.append(name)
        except OSError:
            pass
    return removed


def read_input(path, what="file", limit=MAX_INPUT_BYTES):
    """Return the bytes of the regular file ``path``, checked before anything is read.

    Raises ``FileNotFoundError`` for a missing file and :class:`InputFileError`
    (naming ``what`` and ``path``) for a folder, a FIFO, a device or a socket,
    a file over ``limit`` bytes, or another OS error (permission, symlink loop).
    """
    path = os.fspath(path)
    try:
        # O_NONBLOCK: opening a FIFO with no writer would otherwise wait for ever
        fd = os.open(path, os.O_RDONLY | getattr(os, "O_NONBLOCK", 0))
    except FileNotFoundError:
        raise
    except IsADirectoryError:
        raise InputFileError(f"{path}: is a folder, not a {what}") from None
    except OSError as error:
        raise InputFileError(f"{path}: cannot read the {what}: {error.strerror}") from None
    try:
        info = os.fstat(fd)
        if stat.S_ISDIR(info.st_mode):
            raise InputFileError(f"{path}: is a folder, not a {what}")
        if not stat.S_ISREG(info.st_mode):
            raise InputFileError(f"{path}: not a regular file (a device, FIFO or socket)")
        if info.st_size > limit:
            raise InputFileError(
                f"{path}: {info.st_size} bytes, larger than a {what} can be ({limit} bytes)"
            )
        chunks, size = [], 0
        while True:
            chunk = os.read(fd, 1 << 20)
            if not chunk:
                break
            size += len(chunk)
            if size > limit:  # the file grew while it was read
                raise InputFileError(f"{path}: larger than a {what} can be ({limit} bytes)")
            chunks.append(chunk)
        return b"".join(chunks)
    except OSError as error:
        raise InputFileError(f"{path}: cannot read the {what}: {error.strerror}") from None
    finally:
        os.close(fd)
