"""Every command and subcommand prints its help: ``--help`` exits 0 with a usage line (``sweep
status --help`` once said "--help holds no sweep"; the sweep's help once crashed on a
campaign's "20%")."""
import argparse
import subprocess
import sys

import pytest

from dgcrl_ref import bench, cli, crosscheck
from dgcrl_ref.report import curriculum, figure, sets


def subcommands(parser: argparse.ArgumentParser) -> list[str]:
    """The names of a parser's argparse subcommands (none for a parser without)."""
    return [name for action in parser._actions if isinstance(action, argparse._SubParsersAction)
            for name in action.choices]


def every_command() -> list:
    """(main, argv before --help): ``python -m dgcrl_ref`` and the commands it dispatches to,
    the modules run with ``python -m`` and each of their argparse subcommands."""
    commands = [(cli.main, []), (cli.main, ["report"]), (cli.main, ["sweep"]),
                (cli.main, ["sweep", "status"]), (cli.main, ["build-demos"]), (cli.main, ["rerun"]),
                (curriculum.main, []), (figure.main, []), (sets.main, [])]
    for main, parser in ((crosscheck.main, crosscheck._parser), (bench.main, bench._parser)):
        commands += [(main, [])] + [(main, [name]) for name in subcommands(parser())]
    return commands


@pytest.mark.parametrize("main,args", every_command(),
                         ids=lambda x: (" ".join(x) or "-") if isinstance(x, list) else x.__module__)
def test_every_subcommand_prints_its_help(capsys, main, args):
    try:
        code = main([*args, "--help"])
    except SystemExit as exit_info:
        code = exit_info.code
    printed = capsys.readouterr()
    assert code == 0, printed.err
    assert printed.out.startswith("usage: ") and printed.err == ""


def test_the_sweep_status_help_from_the_shell():
    done = subprocess.run([sys.executable, "-m", "dgcrl_ref", "sweep", "status", "--help"],
                          capture_output=True, text=True, timeout=120)
    assert done.returncode == 0, done.stderr
    assert done.stdout.startswith("usage: python -m dgcrl_ref sweep status")
