"""Atomic file writes: a temporary file in the same folder, then a rename.

Every file the package writes (behaviours, checkpoints, logs, reports,
figures) goes through here, so a crash or a Ctrl-C mid-write leaves the old
file whole, never a half-written one.
"""

import json
import os


def _temporary(path, suffix=""):
    # The same folder, so os.replace is a rename on one file system; the suffix
    # keeps the extension that tells matplotlib which format to write.
    return f"{path}.tmp{os.getpid()}{suffix}"


def write_text(path, text, fsync=False):
    """Write the string ``text`` to ``path`` atomically; ``fsync`` forces it to disk first."""
    path = os.fspath(path)
    tmp = _temporary(path)
    with open(tmp, "w", encoding="utf-8") as handle:
        handle.write(text)
        if fsync:
            handle.flush()
            os.fsync(handle.fileno())
    os.replace(tmp, path)


def write_json(path, data, indent=2):
    """Write ``data`` (JSON-ready) to ``path`` atomically."""
    write_text(path, json.dumps(data, indent=indent))


def save_figure(fig, path, **savefig):
    """Save a matplotlib figure to ``path`` atomically (``savefig`` keywords passed on)."""
    path = os.fspath(path)
    tmp = _temporary(path, os.path.splitext(path)[1])
    fig.savefig(tmp, **savefig)
    os.replace(tmp, path)
