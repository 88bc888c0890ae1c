"""report_errors: the status and the one line of each kind of error."""

import errno
import signal

import pytest

from soldier_deap.errors import report_errors


def _raise(error):
    def call():
        raise error

    return call


@pytest.mark.parametrize(
    ("error", "status", "line"),
    [
        (ValueError("x.txt:3: bad"), 2, "p: error: x.txt:3: bad"),
        (OSError(errno.ENOSPC, "No space left on device", "c.json"), 2,
         "p: error: c.json: No space left on device"),
        (FileNotFoundError("no behaviour file 'b'"), 2, "p: error: no behaviour file 'b'"),
        (ValueError("two\nlines"), 2, "p: error: two lines"),
        (OverflowError("int too large"), 2, "p: error: OverflowError: int too large"),
        (KeyboardInterrupt(), 130, "p: interrupted"),
    ],
)  # fmt: skip
def test_each_error_is_one_line_with_its_status(error, status, line, capsys):
    assert report_errors(_raise(error), "p") == status
    assert capsys.readouterr().err == line + "\n"


def test_usage_errors_and_help_keep_argparse_status():
    assert report_errors(_raise(SystemExit(2))) == 2
    assert report_errors(_raise(SystemExit(0))) == 0
    assert report_errors(_raise(SystemExit(None))) == 0


def test_an_error_that_follows_a_ctrl_c_is_the_ctrl_c(capsys):
    def swallowed():  # as numpy's structured comparison does with a KeyboardInterrupt
        try:
            signal.raise_signal(signal.SIGINT)
        except KeyboardInterrupt:
            raise TypeError("Cannot compare structured arrays") from None

    assert report_errors(swallowed, "p") == 130
    assert capsys.readouterr().err == "p: interrupted (the run's last checkpoint is kept)\n"
    assert signal.getsignal(signal.SIGINT) is signal.default_int_handler  # put back


def test_a_program_error_without_a_ctrl_c_keeps_its_traceback():
    with pytest.raises(TypeError, match="a bug"):
        report_errors(_raise(TypeError("a bug")), "p")
