"""The one-line progress display: what it shows on a terminal and what it logs elsewhere."""
import io

import pytest

from dgcrl_ref import progress as progress_module
from dgcrl_ref.progress import MAX_WIDTH, Progress


class FakeTerminal(io.StringIO):
    def isatty(self):
        return True


def test_terminal_line_shows_seed_task_episode_horizon_return_and_eta():
    stream = FakeTerminal()
    progress = Progress(total_episodes=20, stream=stream)
    for e in range(10):
        progress.episode(seed=6, task=1, tasks=2, episode=e, episodes=10, h=37, ret=-1.5)
    line = stream.getvalue().split("\r")[-1]
    for part in ("seed 6", "task 2/2", "episode 10/10", "h 37", "-1.500", "50.0%", "ETA"):
        assert part in line


def last_line(stream: FakeTerminal) -> str:
    return stream.getvalue().split("\r")[-1]


def test_a_paper_scale_line_fits_an_80_column_terminal(monkeypatch):
    monkeypatch.setenv("COLUMNS", "80")
    stream = FakeTerminal()
    progress = Progress(total_episodes=50 * 100, stream=stream)
    progress.start -= 900  # 15 minutes for the first task: an ETA of 12 hours and more
    for e in range(100):
        progress.episode(seed=405, task=0, tasks=50, episode=e, episodes=100, h=100, ret=-1234.567)
    line = last_line(stream)
    assert len(line) <= MAX_WIDTH
    for part in ("seed 405", "task 1/50", "episode 100/100", "h 100", "-1234.567", "ETA 12:"):
        assert part in line


@pytest.mark.parametrize("columns", ["200", "40"])
def test_the_longest_line_never_wraps(monkeypatch, columns):
    """Huge seeds, budgets, returns and a long ETA: cut to 79 columns, or the terminal's width."""
    monkeypatch.setenv("COLUMNS", columns)
    monkeypatch.setattr(progress_module.time, "monotonic", iter(range(0, 10**9, 10**5)).__next__)
    stream = FakeTerminal()
    progress = Progress(total_episodes=10**9, stream=stream)
    progress.episode(seed=2**32, task=10**6 - 1, tasks=10**6, episode=999, episodes=1000, h=100,
                     ret=-123456789.125)
    line = last_line(stream)
    assert len(line) == min(MAX_WIDTH, int(columns) - 1)  # padded to clear the previous line
    progress.message("task done")
    assert stream.getvalue().endswith("\r" + " " * len(line) + "\rtask done\n")


def test_not_a_terminal_logs_only_messages():
    stream = io.StringIO()
    progress = Progress(total_episodes=5, stream=stream)
    progress.episode(seed=6, task=0, tasks=1, episode=0, episodes=5, h=0, ret=0.0)
    progress.message("task 1/1 done")
    assert stream.getvalue() == "task 1/1 done\n"


def test_disabled_progress_is_silent():
    stream = FakeTerminal()
    progress = Progress(total_episodes=5, stream=stream, enabled=False)
    progress.episode(seed=6, task=0, tasks=1, episode=0, episodes=5, h=0, ret=0.0)
    progress.message("hidden")
    assert stream.getvalue() == ""
