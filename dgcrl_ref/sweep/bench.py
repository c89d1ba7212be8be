"""``python -m dgcrl_ref.bench sweep``: what running points in parallel buys on this machine.

Two measurements, each one fresh sweep per engine setting, in one invocation:

1. throughput: a fixed grid (navigation-v3, dgcrl, ``--points`` seeds, 2 tasks x 10 episodes,
   the paper's networks) with ``--jobs 1`` and with ``--jobs <cores>``; episodes per second
   and their ratio (issue #12's target on 2 cores: >= 1.8);
2. overhead per point: many near-empty points (1 task x 1 episode, hidden 8) on the local
   engine (a spawned process per point) and on a local Ray cluster at ``--jobs <cores>``: wall
   time per point.
"""
from __future__ import annotations

import os
import subprocess
import sys
import tempfile
import time
from pathlib import Path

THROUGHPUT = ["--envs", "navigation-v3", "--methods", "dgcrl", "--no-reference", "--tasks", "2",
              "--episodes", "10"]
OVERHEAD = ["--envs", "navigation-v3", "--methods", "naive", "--no-reference", "--tasks", "1",
            "--episodes", "1", "--hidden", "8"]
SEEDS = (6, 14, 20, 202, 405, 7, 8, 9, 10, 11, 12, 13, 15, 16, 17, 18)


def _timed_sweep(grid: list[str], seeds, jobs: int, engine: str, root: Path) -> float:
    out = root / f"{engine}-{jobs}-{len(seeds)}-{time.monotonic_ns()}"
    command = [sys.executable, "-m", "dgcrl_ref", "sweep", *grid, "--seeds", *map(str, seeds),
               "--jobs", str(jobs), "--engine", engine, "--out", str(out), "--quiet"]
    started = time.monotonic()
    subprocess.run(command, check=True, stdout=subprocess.DEVNULL)
    return time.monotonic() - started


def main(points: int = 4, overhead_points: int = 16, ray: bool = True) -> int:
    cores = os.cpu_count() or 1
    seeds = SEEDS[:points]
    episodes = points * 2 * 10
    with tempfile.TemporaryDirectory() as tmp:
        root = Path(tmp)
        one = _timed_sweep(THROUGHPUT, seeds, 1, "local", root)
        many = _timed_sweep(THROUGHPUT, seeds, cores, "local", root)
        print(f"throughput, {points} points x 2 tasks x 10 episodes (navigation-v3 dgcrl, hidden 400 300):")
        print(f"  --jobs 1      {one:7.1f} s  {episodes / one:6.2f} episodes/s")
        print(f"  --jobs {cores:<6d} {many:7.1f} s  {episodes / many:6.2f} episodes/s")
        print(f"  speed-up {one / many:.2f}x on {cores} cores")
        small = SEEDS[:overhead_points]
        local = _timed_sweep(OVERHEAD, small, cores, "local", root)
        print(f"overhead, {overhead_points} near-empty points at --jobs {cores}:")
        print(f"  local       {local:7.2f} s  {local / overhead_points * 1000:7.1f} ms per point")
        if ray:
            try:
                import ray as _  # noqa: F401  (optional extra)
            except ImportError:
                print("  ray: not installed (pip install -c lock.txt -e '.[ray]')")
                return 0
            remote = _timed_sweep(OVERHEAD, small, cores, "ray", root)
            print(f"  ray (local) {remote:7.2f} s  {remote / overhead_points * 1000:7.1f} ms per point "
                  f"({(remote - local) / overhead_points * 1000:+.1f} ms against local, "
                  "Ray's start included)")
    return 0
