"""What every ``aerialswing`` subcommand shares: argument types, output paths, exit codes.

Exit codes (README "Exit codes"):

- 0 success;
- 2 bad input: an argument argparse or the library refuses (``ValueError``), NaN included, an
  output path that cannot be written; a one-line message on stderr;
- 3 valid input, but no feasible plan (``errors.NoFeasiblePlan``; ``plan`` still writes its
  files);
- 1 an internal error: one line on stderr; ``--debug`` shows the traceback instead (numpy's
  ``LinAlgError`` is a ``ValueError`` but counts here: no input check raises it);
- 130 interrupted (Ctrl-C); 141 the reader of standard output went away (``aerialswing plan ... |
  head``): the command stops without a message, the status a shell gives a process that
  SIGPIPE ended (128 + 13), as ``yes | head`` does. The default SIGPIPE action is not restored
  instead: it would also end the process silently on a broken pipe to a worker process, which is
  an internal error.

Argument types raise ``argparse.ArgumentTypeError``, so argparse prints the usage line and the
reason and exits 2 before any work starts. Output paths are checked (and their folders created)
by :func:`output_folder` / :func:`output_file` before the planning or simulation, so a run never
fails after its work is done.
"""

from __future__ import annotations

import argparse
import math
import os
import re
import sys
import tempfile
from pathlib import Path

from aerialswing.errors import NoFeasiblePlan

EXIT_OK = 0
EXIT_INTERNAL = 1
EXIT_BAD_INPUT = 2
EXIT_INFEASIBLE = 3
EXIT_INTERRUPTED = 130
EXIT_STDOUT_CLOSED = 141

#: seeds are numpy ``SeedSequence`` entropy: non-negative; a sweep's seed + i stays below 2⁶³
MAX_SEED = 10**18


class BadOutput(ValueError):
    """An output path that cannot be written (exit 2)."""


# ---- argument types ---------------------------------------------------------------------------
def integer(minimum: int, maximum: int | None = None):
    """An argparse type: an integer in [minimum, maximum]."""
    def parse(text: str) -> int:
        try:
            value = int(text, 10)
        except ValueError:
            raise argparse.ArgumentTypeError(f"must be an integer, got {text!r}") from None
        if value < minimum or (maximum is not None and value > maximum):
            bound = f">= {minimum}" if maximum is None else f"in [{minimum}, {maximum}]"
            raise argparse.ArgumentTypeError(f"must be an integer {bound}, got {text}")
        return value
    parse.__name__ = "integer"
    return parse


def finite_float(text: str) -> float:
    """An argparse type: a finite number (NaN and inf are refused here, exit 2)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value):
        raise argparse.ArgumentTypeError(f"must be finite, got {text}")
    return value


def yaw_float(text: str) -> float:
    """An argparse type: a yaw in rad, finite and within ``planning.problem.MAX_YAW``."""
    from aerialswing.planning.problem import MAX_YAW

    value = finite_float(text)
    if abs(value) > MAX_YAW:
        raise argparse.ArgumentTypeError(f"|yaw| must be at most {MAX_YAW:g} rad, got {text}")
    return value


#: what argparse takes for a negative number rather than an option: Python 3.13's rule, which
#: also reads ``-1e-3`` and ``-.5e2`` as numbers (3.11's ``^-\d+$|^-\d*\.\d+$`` took ``-1e-3`` for an
#: unknown option, so ``--ball 1 -1e-3 1.6`` failed with "expected 3 arguments"); ``-inf`` and
#: ``-nan`` too, so that they are refused as not finite. No option of this CLI starts with "-"
#: and a digit, "inf" or "nan", so nothing else is read differently.
_NEGATIVE_NUMBER = re.compile(r"^-(\.?\d|inf|nan)", re.IGNORECASE)


def accept_negative_exponents(parser: argparse.ArgumentParser) -> None:
    """Let ``parser`` read ``-1e-3`` as a number (:data:`_NEGATIVE_NUMBER`; argparse keeps the
    rule in an attribute of each parser, subcommands included)."""
    parser._negative_number_matcher = _NEGATIVE_NUMBER


def add_battery_voltage(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--battery-voltage", type=finite_float, default=None, metavar="VOLTS",
                        help="the battery's voltage: sets the rotors' largest thrust from the motor "
                             "table, 22.2 .. 25.2 V (default 25.2, fully charged)")


def robot_model(battery_voltage=None):
    """The Hydrus model the commands plan and fly with, at ``battery_voltage`` (V; None: the
    description's, fully charged). A voltage outside the motor table is bad input (exit 2)."""
    from aerialswing.robot import load_hydrus

    if battery_voltage is None:
        return load_hydrus()
    try:
        return load_hydrus(battery_voltage=battery_voltage)
    except ValueError as error:
        raise ValueError(f"--{str(error).replace('_', '-', 1)}") from None


def add_seed(parser: argparse.ArgumentParser) -> None:
    parser.add_argument("--seed", type=integer(0, MAX_SEED), default=0,
                        help="random seed, >= 0 (default 0)")


def add_threads(parser: argparse.ArgumentParser) -> None:
    from aerialswing.primitives._validate import MAX_THREADS

    parser.add_argument("--threads", type=integer(1, MAX_THREADS), default=None,
                        help="worker threads (default: all cores)")


def add_vector(parser: argparse.ArgumentParser, flag: str, help: str, **keywords) -> None:
    parser.add_argument(flag, type=finite_float, nargs=3, metavar=("X", "Y", "Z"), help=help,
                        **keywords)


# ---- output paths ------------------------------------------------------------------------------
def _writable_folder(flag: str, folder: Path) -> None:
    """Create ``folder`` (and its parents) and prove it writable with a probe file."""
    for parent in (folder, *folder.parents):
        if parent.exists():
            if not parent.is_dir():
                raise BadOutput(f"{flag}: {str(parent)!r} is a file, not a folder")
            break
    try:
        folder.mkdir(parents=True, exist_ok=True)
        with tempfile.TemporaryFile(dir=folder):
            pass
    except OSError as error:
        reason = error.strerror or str(error)
        raise BadOutput(f"{flag}: cannot write to the folder {str(folder)!r}: {reason}") from None


def output_folder(flag: str, path) -> Path:
    """An output folder, created now and known writable (BadOutput otherwise)."""
    folder = Path(path)
    if folder.exists() and not folder.is_dir():
        raise BadOutput(f"{flag}: {str(folder)!r} exists and is not a folder")
    _writable_folder(flag, folder)
    return folder


def output_file(flag: str, path) -> Path | None:
    """An output file whose folder exists (created now) and is writable; None stays None."""
    if path is None:
        return None
    file = Path(path)
    if str(path).endswith(os.sep) or file.is_dir():
        raise BadOutput(f"{flag}: {str(path)!r} is a folder, not a file")
    if file.exists() and not os.access(file, os.W_OK):
        raise BadOutput(f"{flag}: {str(file)!r} is not writable")
    _writable_folder(flag, file.parent)
    return file


def _stdout_closed() -> bool:
    """Whether standard output is a pipe whose reader has gone (poll reports an error on its
    write end); if so, it is pointed at /dev/null so that the interpreter's final flush does not
    fail, and print, again."""
    import select

    try:
        fd = sys.stdout.fileno()
        poll = select.poll()
        poll.register(fd, select.POLLOUT)
        gone = any(event & select.POLLERR for _, event in poll.poll(0))
    except (AttributeError, OSError, ValueError):   # no real file (a test's StringIO, closed)
        return False
    if gone:
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, fd)
        os.close(devnull)
    return gone


# ---- running a command -----------------------------------------------------------------------------
def run_guarded(command: str, func, args, *, debug: bool) -> int:
    """``func(args)`` with the exit-code contract above; every message is one line on stderr."""
    try:
        return func(args)
    except NoFeasiblePlan as error:
        print(f"aerialswing {command}: {error}", file=sys.stderr)
        return EXIT_INFEASIBLE
    except ValueError as error:
        if _numerical_failure(error):
            return _internal_error(command, error, debug)
        print(f"aerialswing {command}: {error}", file=sys.stderr)
        return EXIT_BAD_INPUT
    except KeyboardInterrupt:
        print(f"aerialswing {command}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception as error:  # noqa: BLE001 - the contract: one line, traceback with --debug
        if isinstance(error, BrokenPipeError) and _stdout_closed():
            return EXIT_STDOUT_CLOSED   # (a broken pipe to a worker is an internal error)
        return _internal_error(command, error, debug)


def _numerical_failure(error: ValueError) -> bool:
    """numpy's LinAlgError is a ValueError, but no input check raises it: a singular matrix deep
    in a library is an internal error, not bad input (it read 'aerialswing plan: Singular
    matrix', exit 2, for a ball 1e16 m away that broke the figure)."""
    import numpy as np

    return isinstance(error, np.linalg.LinAlgError)


def _internal_error(command: str, error: Exception, debug: bool) -> int:
    """Exit 1: one line naming the exception (``--debug``: raise it for the traceback)."""
    if debug:
        raise error
    what = str(error).splitlines()[0] if str(error) else ""
    print(f"aerialswing {command}: internal error: {type(error).__name__}"
          + (f": {what}" if what else "") + " (run with --debug for the traceback)",
          file=sys.stderr)
    return EXIT_INTERNAL
