"""What every command shares: one-line argument errors, argument types, and the exit codes of
:mod:`dgcrl_ref.errors` (0 done, 2 bad input, 3 a sweep's failed points, 130 Ctrl-C, 1 a bug,
with its traceback)."""
from __future__ import annotations

import argparse
import errno
import math
import sys
import traceback
from typing import Callable

from dgcrl_ref.errors import EXIT_BUG, EXIT_INTERRUPTED, EXIT_USAGE, UsageError
from dgcrl_ref.provenance import physical_memory

BUG_REPORT = ("this is a bug in dgcrl_ref; please report it with the command you ran "
              "and the traceback above")


class ArgumentParser(argparse.ArgumentParser):
    """argparse with the project's contract: a bad argument is one line on stderr, exit code 2."""

    def error(self, message: str):
        self.exit(EXIT_USAGE, f"{self.prog}: error: {message} (see {self.prog} --help)\n")


def _integer(text: str, what: str) -> int:
    try:
        return int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not {what}") from None


def positive_int(text: str) -> int:
    """An integer >= 1 (tasks, episodes, widths, budgets)."""
    value = _integer(text, "a positive integer")
    if value <= 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive integer")
    return value


def non_negative_int(text: str) -> int:
    """An integer >= 0 (a rollback step Delta_h)."""
    value = _integer(text, "a non-negative integer")
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a non-negative integer")
    return value


def seed(text: str) -> int:
    """A run seed: an integer >= 0 (numpy.random.SeedSequence takes no negative entropy)."""
    value = _integer(text, "a seed (a non-negative integer)")
    if value < 0:
        raise argparse.ArgumentTypeError(f"{text!r} is not a seed (a non-negative integer)")
    return value


def add_seeds_filter(parser: argparse.ArgumentParser) -> None:
    """``--seeds``, for the reports: only the runs of these seeds (e.g. a study's 3 seeds, so its
    variants and the main runs they are compared with share their seeds)."""
    parser.add_argument("--seeds", nargs="+", type=seed, default=[], metavar="SEED",
                        help="only the runs of these seeds (default: every run found)")


def positive_float(text: str) -> float:
    """A finite number > 0 (durations)."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"{text!r} is not a number") from None
    if not 0 < value < float("inf"):
        raise argparse.ArgumentTypeError(f"{text!r} is not a positive number")
    return value


def fraction_or_path(text: str) -> str | float:
    """``--demos``: a fraction in (0, 1] of the shipped initial set, or a directory."""
    try:
        value = float(text)
    except ValueError:
        return text
    if not 0 < value <= 1:
        raise argparse.ArgumentTypeError(f"a demonstration fraction must be in (0, 1], got {text}")
    return value


MEMORY_SHARE = 0.8
"""Work whose estimated memory exceeds this share of the machine's physical memory is refused."""


def memory_text(size: int) -> str:
    """A byte count as MiB or GiB, for the memory refusals."""
    return f"{size / 2**30:.1f} GiB" if size >= 2**27 else f"{math.ceil(size / 2**20)} MiB"


def too_large(parts: dict[str, int]) -> str | None:
    """Why work whose estimate is ``parts`` (bytes by part) cannot run here, or None if it fits.

    The commands check their estimate before any work, so that a budget too large is one line
    and exit code 2, not a MemoryError traceback (or hours of swapping) part-way through.
    """
    total, available = sum(parts.values()), physical_memory()
    if available is None or total <= MEMORY_SHARE * available:
        return None
    detail = ", ".join(f"{name} {memory_text(size)}" for name, size in parts.items())
    return (f"would need about {memory_text(total)} of memory"
            + (f" ({detail})" if len(parts) > 1 else "")
            + f", more than {MEMORY_SHARE:.0%} of this machine's {memory_text(available)}")


def os_error_message(err: OSError) -> str:
    """One line for a failed file operation, naming the file and what the system said."""
    where = f"{err.filename}: " if err.filename else ""
    reason = err.strerror or str(err)
    if err.errno in (errno.ENOSPC, errno.EFBIG, errno.EDQUOT):
        reason += " (the disk is full or a file-size limit was reached)"
    return f"{where}{reason}"


def run_command(prog: str, main: Callable[[], int]) -> int:
    """Run ``main()`` under the exit-code contract of :mod:`dgcrl_ref.errors`.

    ``main`` handles what it can say better itself (a run's Ctrl-C names the checkpoint);
    whatever escapes is mapped here: UsageError and OSError to one line and 2, KeyboardInterrupt
    to 130, argparse's exits to their code (so the caller always gets an int back), anything
    else is a bug: traceback, a request to report it, and 1.
    """
    try:
        return main()
    except SystemExit as exit_:  # argparse: --help (0) or a refused argument (2, already printed)
        return exit_.code if isinstance(exit_.code, int) else EXIT_USAGE
    except UsageError as err:
        print(f"{prog}: error: {err}", file=sys.stderr)
        return EXIT_USAGE
    except OSError as err:
        print(f"{prog}: error: {os_error_message(err)}", file=sys.stderr)
        return EXIT_USAGE
    except KeyboardInterrupt:
        print(f"\n{prog}: interrupted", file=sys.stderr)
        return EXIT_INTERRUPTED
    except Exception:  # noqa: BLE001  (the contract: any other exception is a bug, shown whole)
        traceback.print_exc()
        print(f"{prog}: {BUG_REPORT}", file=sys.stderr)
        return EXIT_BUG
