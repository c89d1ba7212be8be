"""Where sweep points run: a local process pool (default) or Ray tasks, behind one small interface.

Both run :func:`run_point` in a fresh process limited to one BLAS/OpenMP thread (the variables
below, set before NumPy loads there), so ``--jobs N`` points use N cores. A point writes its own
run directory and ``run.log``; the engine only hands back its status.
"""
from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
import time
import traceback
from concurrent.futures import FIRST_COMPLETED, ProcessPoolExecutor
from concurrent.futures import wait as wait_futures
from pathlib import Path

from dgcrl_ref.errors import UsageError

THREAD_VARIABLES = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""One BLAS/OpenMP thread per worker: NumPy's BLAS reads these only when it loads."""
RAY_HINT = "pip install -c lock.txt -e '.[ray]'"


def run_point(sweep_dir: str, point: dict) -> dict:
    """Run (or resume) one point; never raises: a failure is returned, and written to run.log."""
    from dgcrl_ref.config import resolve_config
    from dgcrl_ref.progress import Progress
    from dgcrl_ref.runner import RUN_LOG, holds_run, run
    from dgcrl_ref.sweep.points import Point

    started = time.monotonic()
    spec = Point.from_json(point)
    run_dir = Path(sweep_dir) / spec.id
    run_dir.mkdir(parents=True, exist_ok=True)
    with open(run_dir / RUN_LOG, "a") as log, contextlib.redirect_stdout(log), \
            contextlib.redirect_stderr(log):
        try:
            config = resolve_config(spec.env, spec.method, spec.seed, **spec.settings(Path(sweep_dir)))
            if config.backend == "torch":
                import torch

                torch.set_num_threads(1)
            progress = Progress(config.tasks * config.episodes, stream=log)
            run(config, run_dir, resume=holds_run(run_dir), progress=progress,
                command=f"python -m dgcrl_ref sweep (point {spec.id})")
        except Exception as err:  # noqa: BLE001  (a failing point must not stop the others)
            traceback.print_exc(file=log)
            return {"status": "failed", "error": f"{type(err).__name__}: {err}",
                    "wall_time_s": round(time.monotonic() - started, 1)}
    return {"status": "done", "error": None, "wall_time_s": round(time.monotonic() - started, 1)}


def _die_with_the_driver() -> None:
    """Worker initializer: on Linux, the kernel kills the worker when the driver dies (a killed
    sweep must not leave runs going on that a rerun would resume at the same time)."""
    if sys.platform.startswith("linux"):
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)


class LocalEngine:
    """A pool of ``jobs`` worker processes on this machine."""

    name = "local"

    def __init__(self, jobs: int):
        os.environ.update(THREAD_VARIABLES)  # inherited by the workers, read by NumPy as it loads
        self.pool = ProcessPoolExecutor(jobs, mp_context=multiprocessing.get_context("spawn"),
                                        initializer=_die_with_the_driver)

    def submit(self, sweep_dir: Path, point: dict):
        return self.pool.submit(run_point, str(sweep_dir), point)

    def finished(self, handles: list, timeout: float) -> list:
        done, _ = wait_futures(handles, timeout=timeout, return_when=FIRST_COMPLETED)
        return [(h, h.result()) for h in done]

    def close(self) -> None:
        self.pool.shutdown(wait=False, cancel_futures=True)


class RayEngine:
    """Ray tasks on an existing cluster (``address``) or on a local one started here.

    Every node must see the sweep directory at the same path (shared storage: README, "Sweeps
    on a Ray cluster"); each task asks for one CPU, or one GPU for ``--device cuda``.
    """

    name = "ray"

    def __init__(self, jobs: int, address: str | None, gpu: bool):
        try:
            import ray
        except ImportError as err:
            raise UsageError(f"--engine ray needs the ray extra: {RAY_HINT}") from err
        self.ray = ray
        options = dict(runtime_env={"env_vars": THREAD_VARIABLES}, log_to_driver=False,
                       include_dashboard=False)
        if address is None:
            options["num_cpus"] = jobs
        try:
            ray.init(address=address, **options)
        except ConnectionError as err:
            raise UsageError(f"--address {address}: no Ray cluster answers there ({err})") from err
        self.remote = ray.remote(num_cpus=1, num_gpus=1 if gpu else 0, max_retries=0)(run_point)

    def submit(self, sweep_dir: Path, point: dict):
        return self.remote.remote(str(sweep_dir), point)

    def finished(self, handles: list, timeout: float) -> list:
        done, _ = self.ray.wait(handles, num_returns=1, timeout=timeout)
        return [(h, self.ray.get(h)) for h in done]

    def close(self) -> None:
        self.ray.shutdown()


def make_engine(name: str, jobs: int, address: str | None = None, gpu: bool = False):
    if name == "local":
        if address is not None:
            raise UsageError("--address applies to --engine ray only")
        return LocalEngine(jobs)
    if name == "ray":
        return RayEngine(jobs, address, gpu)
    raise UsageError(f"unknown engine {name!r}; choose from local, ray")
