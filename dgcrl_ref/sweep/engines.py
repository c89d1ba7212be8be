"""Where sweep points run: local processes (default) or Ray tasks, behind one small interface.

Both run :func:`run_point` in a process limited to one BLAS/OpenMP thread (the variables below,
set before NumPy loads there), so ``--jobs N`` points use N cores. A point writes its own run
directory and ``run.log``; the engine hands back its outcome, and turns whatever ends a point
from outside (a worker killed by the kernel, a Ray task error) into a failed outcome of that
point alone:

* ``submit(sweep_dir, point)``: start a point, returning a handle;
* ``finished(handles, timeout)``: the (handle, outcome) pairs that ended within ``timeout`` s,
  an outcome being ``{"status": "done"|"failed", "error": str|None, "wall_time_s": s|None}``
  (None: the engine could not measure it, the driver does);
* ``cancel(handle)``: stop a running point now (``--timeout``); ``close()``: stop them all.
"""
from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import multiprocessing.connection
import os
import signal
import socket
import sys
import time
import traceback
from dataclasses import dataclass
from pathlib import Path

from dgcrl_ref.commandline import os_error_message
from dgcrl_ref.errors import UsageError
from dgcrl_ref.io import unwritable_reason

THREAD_VARIABLES = {"OPENBLAS_NUM_THREADS": "1", "OMP_NUM_THREADS": "1", "MKL_NUM_THREADS": "1"}
"""One BLAS/OpenMP thread per worker: NumPy's BLAS reads these only when it loads."""
RAY_HINT = "pip install -c lock.txt -e '.[ray]'"
CONNECT_TIMEOUT_S = 3.0
"""How long ``--address`` may take to accept a TCP connection before the sweep is refused."""


def run_point(sweep_dir: str, point: dict) -> dict:
    """Run (or resume) one point; never raises: a failure, a run directory that cannot be made
    included, is returned, and written to run.log when there is one."""
    started = time.monotonic()
    run_dir = Path(sweep_dir) / point["id"]
    try:
        log = _open_run_log(run_dir)
    except OSError as err:
        return _outcome("failed", unwritable_reason(run_dir) or os_error_message(err), started)
    with log, contextlib.redirect_stdout(log), contextlib.redirect_stderr(log):
        print(f"{time.strftime('%Y-%m-%d %H:%M:%S')} sweep: point {point['id']} starts in pid "
              f"{os.getpid()} on {socket.gethostname()}", flush=True)
        try:
            _run(Path(sweep_dir), point, log)
        except Exception as err:  # noqa: BLE001  (a failing point must not stop the others)
            traceback.print_exc(file=log)
            return _outcome("failed", f"{type(err).__name__}: {err}", started)
    return _outcome("done", None, started)


def _open_run_log(run_dir: Path):
    from dgcrl_ref.runner import RUN_LOG

    run_dir.mkdir(parents=True, exist_ok=True)
    return open(run_dir / RUN_LOG, "a")


def _run(sweep_dir: Path, point: dict, log) -> None:
    from dgcrl_ref.methods import per_task, resolve, run
    from dgcrl_ref.progress import Progress
    from dgcrl_ref.runner import holds_run
    from dgcrl_ref.sweep.points import Point

    spec = Point.from_json(point)
    run_dir = sweep_dir / spec.id
    config = resolve(spec.env, spec.method, spec.seed, **spec.settings(sweep_dir))
    if getattr(config, "backend", None) == "torch":
        import torch

        torch.set_num_threads(1)
    progress = Progress(config.tasks * per_task(config), stream=log)
    run(config, run_dir, resume=holds_run(run_dir), progress=progress,
        command=f"python -m dgcrl_ref sweep (point {spec.id})")


def _outcome(status: str, error: str | None, started: float) -> dict:
    return {"status": status, "error": error, "wall_time_s": round(time.monotonic() - started, 1)}


# --------------------------------------------------------------------------- local processes


def _die_with_the_driver(driver_pid: int) -> None:
    """On Linux, have the kernel kill this worker when the driver dies (a killed sweep must not
    leave runs going on that a rerun would resume at the same time)."""
    if sys.platform.startswith("linux"):
        PR_SET_PDEATHSIG = 1
        ctypes.CDLL(None).prctl(PR_SET_PDEATHSIG, signal.SIGKILL)
        if os.getppid() != driver_pid:  # the driver died before prctl: no signal will come
            os._exit(1)


def _point_process(sweep_dir: str, point: dict, results, driver_pid: int) -> None:
    """A local worker: one point, its outcome sent back through ``results``. Ctrl-C is the
    driver's alone: it stops every point and says how to go on (a worker's own
    KeyboardInterrupt would first reach the driver as a failed point)."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    _die_with_the_driver(driver_pid)
    results.send(run_point(sweep_dir, point))


def death_message(exitcode: int | None) -> str:
    """What ended a worker that never sent its outcome (an out-of-memory kill is a SIGKILL)."""
    if exitcode is not None and exitcode < 0:
        try:
            name = signal.Signals(-exitcode).name
        except ValueError:
            name = str(-exitcode)
        return f"worker died: killed by signal {name}"
    return f"worker died: exit code {exitcode} before it reported"


@dataclass(eq=False)
class _Worker:
    """A running point's process, and the read end of the pipe only that process writes to."""

    process: multiprocessing.process.BaseProcess
    results: multiprocessing.connection.Connection


class LocalEngine:
    """One spawned process per running point (the driver starts at most ``--jobs``).

    A process of its own per point, rather than a pool, is what makes a worker killed from
    outside fail only its point: a ProcessPoolExecutor breaks whole and loses the future of every
    running point, while here the driver learns which point died and by which signal.
    """

    name = "local"

    def __init__(self):
        os.environ.update(THREAD_VARIABLES)  # inherited by the workers, read by NumPy as it loads
        self.context = multiprocessing.get_context("spawn")
        self.workers: set[_Worker] = set()

    def submit(self, sweep_dir: Path, point: dict) -> _Worker:
        receiver, sender = self.context.Pipe(duplex=False)
        process = self.context.Process(target=_point_process, name=f"sweep point {point['id']}",
                                       args=(str(sweep_dir), point, sender, os.getpid()))
        process.start()
        sender.close()  # the worker holds the only write end: its death reads as end of file
        worker = _Worker(process, receiver)
        self.workers.add(worker)
        return worker

    def finished(self, handles: list, timeout: float) -> list:
        ready = multiprocessing.connection.wait([w.results for w in handles], timeout)
        return [(w, self._outcome(w)) for w in handles if w.results in ready]

    def _outcome(self, worker: _Worker) -> dict:
        try:
            outcome = worker.results.recv()
        except EOFError:  # the worker ended without a word: killed, or crashed in the interpreter
            outcome = None
        worker.process.join()
        self._forget(worker)
        return outcome or {"status": "failed", "error": death_message(worker.process.exitcode),
                           "wall_time_s": None}

    def cancel(self, worker: _Worker) -> None:
        worker.process.kill()
        worker.process.join()
        self._forget(worker)

    def _forget(self, worker: _Worker) -> None:
        worker.results.close()
        self.workers.discard(worker)

    def close(self) -> None:
        """Stop the points still running (a rerun resumes them from their checkpoints)."""
        for worker in list(self.workers):
            self.cancel(worker)


# --------------------------------------------------------------------------- Ray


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
            # "local", not None: Ray would otherwise join a cluster already running on this
            # machine, or the one RAY_ADDRESS names, and ignore num_cpus.
            address, options["num_cpus"] = "local", jobs
        elif address != "auto":
            check_reachable(address)
        try:
            ray.init(address=address, **options)
        except ConnectionError as err:
            raise UsageError(f"--address {address}: no Ray cluster answers there ({err})") from err
        self.remote = ray.remote(num_cpus=1, num_gpus=1 if gpu else 0, max_retries=0)(run_point)

    def submit(self, sweep_dir: Path, point: dict):
        return self.remote.remote(str(sweep_dir), point)

    def finished(self, handles: list, timeout: float) -> list:
        done, _ = self.ray.wait(handles, num_returns=1, timeout=timeout)
        return [(ref, self._outcome(ref)) for ref in done]

    def _outcome(self, ref) -> dict:
        """The task's outcome; a task that Ray itself failed (its worker crashed or was killed,
        its node died, ...) is that point's failure, with the first line of Ray's message."""
        try:
            return self.ray.get(ref)
        except self.ray.exceptions.RayError as err:
            first = next((line for line in str(err).splitlines() if line.strip()), "")
            return {"status": "failed", "error": f"{type(err).__name__}: {first.strip()}",
                    "wall_time_s": None}

    def cancel(self, ref) -> None:
        self.ray.cancel(ref, force=True)

    def close(self) -> None:
        self.ray.shutdown()


def check_reachable(address: str) -> None:
    """Refuse within seconds an ``--address`` where nothing accepts a TCP connection (ray.init
    would retry for a long while before it gives up)."""
    host, colon, port = address.removeprefix("ray://").rpartition(":")
    if not colon or not port.isdigit() or not host:
        raise UsageError(f"--address {address}: expected HOST:PORT (the head node's GCS port, "
                         "6379 unless ray start was told otherwise) or auto")
    try:
        socket.create_connection((host.strip("[]"), int(port)), timeout=CONNECT_TIMEOUT_S).close()
    except OSError as err:
        raise UsageError(f"--address {address}: nothing answers there ({err.strerror or err}); "
                         "is the cluster started (ray start --head)?") from err


def make_engine(name: str, jobs: int, address: str | None = None, gpu: bool = False):
    if name == "local":
        if address is not None:
            raise UsageError("--address applies to --engine ray only")
        return LocalEngine()
    if name == "ray":
        return RayEngine(jobs, address, gpu)
    raise UsageError(f"unknown engine {name!r}; choose from local, ray")
