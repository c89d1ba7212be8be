"""The error contract of every command (SPEC.md section 3, "Errors and exit codes").

==========  =====================================================================================
exit code   meaning
==========  =====================================================================================
0           done
2           bad input or an environment that cannot hold the work, found before any work where
            possible: a bad argument, an unreadable or damaged file, a place that cannot be
            written, a full disk. One line on stderr says what and where; no traceback.
3           some sweep points failed or were skipped; the sweep's other points are done;
            sweep.json and each point's run.log say why.
130         interrupted (Ctrl-C). One line says what was kept and how to go on.
1           a bug in dgcrl_ref: the traceback is printed with a request to report it.
==========  =====================================================================================
"""
from __future__ import annotations

EXIT_OK = 0
EXIT_BUG = 1
EXIT_USAGE = 2
EXIT_FAILED_POINTS = 3
"""A sweep ended with failed or skipped points (not 1: that would say dgcrl_ref has a bug)."""
EXIT_INTERRUPTED = 130
"""128 + SIGINT, the shell's code for a process ended by Ctrl-C."""


class UsageError(ValueError):
    """Bad input for a command: its message is shown to the user as one line, exit code 2."""
