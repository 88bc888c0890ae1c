"""How a command reports what went wrong: one line on stderr and an exit status.

:func:`report_errors` wraps a command (``soldier-deap``, ``experiments/*.py``):
a user's bad input (a file, a value, an option) becomes one line that names it
and status 2, a Ctrl-C status 130; anything else is a bug and keeps its
traceback.
"""

import signal
import sys

from soldier_deap.arena import MapError
from soldier_deap.atomic import os_error_message
from soldier_deap.programs.files import BehaviourFileError
from soldier_deap.programs.parse import ProgramSyntaxError

USER_ERRORS = (MapError, ProgramSyntaxError, BehaviourFileError, ValueError, OSError)
"""What a user's input can cause: each is reported in one line, never a traceback.
(Checkpoint, folder, option and file errors are ``ValueError`` subclasses.)"""


def report_errors(call, prog="soldier-deap"):
    """Return ``call()``'s exit status, or report a user's error in one line on stderr.

    2 for bad input (a file, a value, an option: the message names it; also
    ``argparse``'s usage errors, whose ``SystemExit`` is turned into a status
    so that SCOOP does not print it as a traceback), 130 for Ctrl-C (as
    shells give a process that SIGINT ended). Any error that comes after a
    Ctrl-C counts as the Ctrl-C: a ``KeyboardInterrupt`` raised inside numpy
    can come out as a ``TypeError``.
    """
    signalled = []
    previous = _note_interrupts(signalled)
    try:
        return call()
    except SystemExit as done:  # argparse: --help (0) or a usage error (2), already printed
        code = done.code
        return code if isinstance(code, int) else (0 if code is None else 2)
    except KeyboardInterrupt:
        print(f"{prog}: interrupted", file=sys.stderr)
        return 130
    except Exception as error:
        if signalled or parallel_interrupted():
            print(f"{prog}: interrupted (the run's last checkpoint is kept)", file=sys.stderr)
            return 130
        return _report(error, prog)
    finally:
        if previous is not None:
            signal.signal(signal.SIGINT, previous)


def parallel_interrupted():
    """Whether SCOOP's root took a Ctrl-C or SIGTERM (:mod:`.parallel`'s own handler)."""
    from soldier_deap.evolution import parallel

    return bool(parallel._INTERRUPTED)


def _note_interrupts(signalled):
    # Python's own Ctrl-C handler, noting that it ran; returns the handler to restore.
    try:
        if signal.getsignal(signal.SIGINT) is not signal.default_int_handler:
            return None

        def handler(signum, frame):
            signalled.append(signum)
            signal.default_int_handler(signum, frame)

        return signal.signal(signal.SIGINT, handler)
    except ValueError:  # not the main thread
        return None


def _report(error, prog):
    if isinstance(error, OSError):  # a folder for a file, a read-only folder, a full disk...
        print(f"{prog}: error: {_one_line(os_error_message(error))}", file=sys.stderr)
        return 2
    if isinstance(error, USER_ERRORS):
        print(f"{prog}: error: {_one_line(str(error))}", file=sys.stderr)
        return 2
    if isinstance(error, (OverflowError, MemoryError, RecursionError)):
        # a value too large for what it asks (the options' bounds should catch it first)
        print(f"{prog}: error: {type(error).__name__}: {_one_line(str(error))}", file=sys.stderr)
        return 2
    raise error


def _one_line(text):
    return " ".join(part.strip() for part in str(text).splitlines()) or "(no message)"
