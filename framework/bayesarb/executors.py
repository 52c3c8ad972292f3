"""Where trials run: one interface, an embedded executor on local processes and a Dask one.

A *trial* is (point, arm, index, seed): point indexes the scenario it runs on (a sweep
has many, ``compare`` one). An executor receives a :class:`Job` (the scenarios, and
what builds a controller) and a list of :class:`Trial`, runs them, and hands every
:class:`TrialOutcome` to ``on_result`` in the calling process as soon as it is back.
What a trial computes depends only on its scenario, arm and seed, so every executor
and every number of workers gives the same outcomes; only their order differs.

:class:`LocalExecutor` (the default) runs trials in this process (one job) or on worker
processes fed small batches through a pipe each. Workers send every trial back the
moment it ends (not per batch), so an interruption keeps every finished trial. Ctrl-C
stops the workers within a fraction of a second: each gets SIGTERM, which aborts the
trial it is running (a message already being sent is completed first: SIGTERM is
blocked while sending), the parent reads what they already sent, and kills any worker
left after :data:`STOP_GRACE_S`. A worker that dies (killed, out of memory) is replaced
and its unfinished trials run again; a trial that kills :data:`MAX_WORKER_DEATHS`
workers is recorded as failed.

:class:`DaskExecutor` sends batches of trials to a ``dask.distributed`` cluster: a
:class:`~distributed.LocalCluster` it starts, or an existing scheduler. Dask is
imported only here, only when used (``pip install bayesarb[dask]``). Batches are
coarse (about :data:`DASK_TASK_TRIALS` trials) because a task costs the scheduler far
more than a pipe message; their trials come back when the batch ends. Dask reruns the
batch of a worker that dies on another worker.

A trial that raises is an outcome with an ``error`` (type, message, traceback), not an
exception: the caller decides whether the run goes on (``sweep``) or stops
(``compare``). Bad input raised on a worker (a plugin the worker lacks, a model file
not found there) is marked ``input_error``.
"""

from __future__ import annotations

import math
import multiprocessing
import os
import signal
import sys
import time
import traceback
import uuid
from collections import OrderedDict, deque
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass, field
from typing import Any

from .errors import InputError
from .scenario import Scenario

__all__ = [
    "Trial",
    "TrialOutcome",
    "Job",
    "Executor",
    "LocalExecutor",
    "DaskExecutor",
    "make_executor",
    "run_trial",
    "close_controllers",
    "Progress",
    "STOP_GRACE_S",
    "MAX_WORKER_DEATHS",
    "DASK_TASK_TRIALS",
]

#: seconds the workers get to stop after SIGTERM before they are killed
STOP_GRACE_S = 0.5
#: a trial that takes down this many worker processes is recorded as failed
MAX_WORKER_DEATHS = 2
#: trials per Dask task at most: about a second of work, so scheduling stays a small share
DASK_TASK_TRIALS = 64
#: controllers kept per process (a sweep visits many points; each holds a world)
CONTROLLER_CACHE = 8


@dataclass(frozen=True)
class Trial:
    """One trial: ``arm`` on the scenario of ``point``, the ``index``-th with ``seed``."""

    point: int
    arm: str
    index: int
    seed: int
    trace: bool = False
    truth: bool = False  # the world's ground truth in every trace row (needs trace)

    @property
    def key(self) -> tuple[int, str, int]:
        return (self.point, self.arm, self.index)


@dataclass
class TrialOutcome:
    """What came back from a trial: the episode summary, or the error it raised."""

    trial: Trial
    summary: dict[str, Any] | None
    trace: list[dict[str, Any]] | None = None
    error: dict[str, Any] | None = None
    duration_s: float = 0.0
    worker: str = ""


@dataclass
class Job:
    """What the trials of one run share: the scenario of every point, and the factory
    ``factory(scenario, arm)`` that builds a controller (default
    :func:`bayesarb.experiment.make_controller`; tests pass fakes)."""

    scenarios: Mapping[int, Scenario]
    factory: Callable[[Scenario, str], Any] | None = None
    id: str = field(default_factory=lambda: uuid.uuid4().hex)


# -- the worker side: the same on every executor ----------------------------------------

_CONTROLLERS: OrderedDict[tuple[str, int, str], Any] = OrderedDict()


def _controller(job: Job, point: int, arm: str) -> Any:
    key = (job.id, point, arm)
    controller = _CONTROLLERS.get(key)
    if controller is not None:
        _CONTROLLERS.move_to_end(key)
        return controller
    factory = job.factory
    if factory is None:
        from . import experiment

        factory = experiment._default_factory  # looked up now: the seam tests replace
    controller = _CONTROLLERS[key] = factory(job.scenarios[point], arm)
    while len(_CONTROLLERS) > CONTROLLER_CACHE:
        _, old = _CONTROLLERS.popitem(last=False)
        _close(old)
    return controller


def _close(controller: Any) -> None:
    close = getattr(controller, "close", None)
    if close is not None:
        try:
            close()
        except Exception:  # noqa: BLE001 - tidying a world must not mask results
            pass


def close_controllers(job: Job | None = None) -> None:
    """Close this process's cached controllers (of ``job`` only, when given)."""
    for key in [k for k in _CONTROLLERS if job is None or k[0] == job.id]:
        _close(_CONTROLLERS.pop(key))


def _describe(exc: BaseException) -> dict[str, Any]:
    return {
        "type": type(exc).__name__,
        "message": str(exc),
        "input_error": isinstance(exc, InputError),
        "traceback": traceback.format_exc(),
    }


def run_trial(job: Job, trial: Trial, worker: str = "") -> TrialOutcome:
    """Run one trial in this process (every executor's workers call this)."""
    started = time.perf_counter()
    try:
        episode = _controller(job, trial.point, trial.arm).run(trial.seed, trace=trial.trace, truth=trial.truth)
    except Exception as exc:  # noqa: BLE001 - recorded with the trial's seed; the caller decides
        return TrialOutcome(trial, None, None, _describe(exc), time.perf_counter() - started, worker)
    return TrialOutcome(trial, dict(episode.summary), list(episode.trace) if trial.trace else None, None,
                        time.perf_counter() - started, worker)


def _limit_threads() -> None:
    # n workers on n cores: a multi-threaded BLAS in every worker would only oversubscribe
    try:
        from threadpoolctl import threadpool_limits

        threadpool_limits(1)
    except ImportError:  # optional: without it the workers keep the BLAS default
        pass


# -- the interface ----------------------------------------------------------------------


class Executor:
    """Runs trials; subclasses set ``name`` and ``workers`` and implement :meth:`run`.

    ``run(job, trials, on_result)`` returns when every trial has been handed to
    ``on_result`` (in completion order). If ``on_result`` returns true, no further
    trials are started; those already handed to a worker finish and are delivered, then
    ``run`` returns. If ``on_result`` raises, or the run is interrupted, the workers are
    stopped and the exception propagates; every trial that finished before that has
    been delivered.
    """

    name = "executor"
    workers = 1
    #: seconds spent starting the executor (a Dask cluster), reported apart from the run
    startup_s = 0.0

    def start(self) -> None:
        """Start what the executor needs (a cluster, a connection); :meth:`run` calls it too."""

    def run(self, job: Job, trials: Sequence[Trial], on_result: Callable[[TrialOutcome], bool | None]) -> None:
        raise NotImplementedError

    def describe(self) -> str:
        return f"{self.name} ({self.workers} worker{'s' if self.workers != 1 else ''})"

    def close(self) -> None:
        """Release what the executor started (processes, a cluster)."""

    def __enter__(self) -> "Executor":
        return self

    def __exit__(self, *exc: Any) -> None:
        self.close()


def make_executor(name: str = "local", jobs: int | None = None, scheduler: str | None = None) -> Executor:
    """The executor a command line asks for: ``local`` (``jobs`` processes, default every
    core) or ``dask`` (a LocalCluster of ``jobs`` workers, or the cluster at ``scheduler``)."""
    if jobs is not None and int(jobs) < 1:
        raise InputError(f"--jobs must be at least 1, got {jobs}", key_path="jobs")
    if name == "local":
        if scheduler is not None:
            raise InputError("--scheduler needs --executor dask", key_path="scheduler")
        return LocalExecutor(jobs)
    if name == "dask":
        return DaskExecutor(scheduler=scheduler, workers=jobs)
    from .errors import UnknownNameError

    raise UnknownNameError("executor", name, ["local", "dask"], key_path="executor")


# -- local processes ----------------------------------------------------------------------


class _Stop(BaseException):
    """Raised in a worker by SIGTERM: abandon the running trial and exit."""


def _on_sigterm(signum: int, frame: Any) -> None:
    raise _Stop()


def _die_with_parent() -> None:
    # Linux: a worker whose parent is killed gets SIGTERM instead of running on alone
    if sys.platform.startswith("linux"):
        try:
            import ctypes

            ctypes.CDLL("libc.so.6", use_errno=True).prctl(1, signal.SIGTERM)  # PR_SET_PDEATHSIG
        except (OSError, AttributeError):  # pragma: no cover - best effort
            pass


def _send(conn: Any, message: Any) -> None:
    # SIGTERM waits until the message is whole in the pipe: the parent never reads half of one
    signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
    try:
        conn.send(message)
    finally:
        signal.pthread_sigmask(signal.SIG_UNBLOCK, {signal.SIGTERM})


_FORK_JOB: Job | None = None  # the job a forked worker inherits instead of unpickling it


def _worker_main(conn: Any, name: str) -> None:
    signal.signal(signal.SIGINT, signal.SIG_IGN)  # Ctrl-C is the parent's to handle
    signal.signal(signal.SIGTERM, _on_sigterm)
    _die_with_parent()
    _limit_threads()
    try:
        job = _FORK_JOB if _FORK_JOB is not None else conn.recv()
        while True:
            batch = conn.recv()
            if batch is None:
                break
            for trial in batch:
                _send(conn, run_trial(job, trial, name))
    except (_Stop, EOFError, BrokenPipeError, ConnectionResetError):
        pass
    finally:
        signal.pthread_sigmask(signal.SIG_BLOCK, {signal.SIGTERM})
        try:
            close_controllers()
        except BaseException:  # noqa: BLE001 - exiting anyway
            pass
    os._exit(0)  # no atexit handlers of the parent's modules in a forked child


def _mp_context() -> Any:
    # fork shares the loaded plugins and models with the workers at no cost; elsewhere
    # (no fork on the platform) the default start method is used
    if "fork" in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("fork")
    return multiprocessing.get_context()


class _Worker:
    def __init__(self, ctx: Any, name: str, job: Job) -> None:
        self.name = name
        self.conn, child = ctx.Pipe(duplex=True)
        self.process = ctx.Process(target=_worker_main, args=(child, name), name=f"bayesarb-{name}", daemon=True)
        self.process.start()
        child.close()  # only the child holds its end: its death reads as EOF here
        self.batches: deque[list[Trial]] = deque()  # sent, not finished; the first is running
        if ctx.get_start_method() != "fork":
            self.conn.send(job)

    def give(self, batch: list[Trial]) -> None:
        self.batches.append(list(batch))
        self.conn.send(batch)

    def finished(self, key: tuple[int, str, int]) -> None:
        current = self.batches[0]
        current[:] = [t for t in current if t.key != key]
        if not current:
            self.batches.popleft()

    def unfinished(self) -> list[Trial]:
        return [t for b in self.batches for t in b]


class LocalExecutor(Executor):
    """Trials on this machine: in this process with one job, else on worker processes."""

    name = "local"

    def __init__(self, jobs: int | None = None) -> None:
        self.workers = int(jobs) if jobs else (os.cpu_count() or 1)

    def run(self, job: Job, trials: Sequence[Trial], on_result: Callable[[TrialOutcome], bool | None]) -> None:
        trials = list(trials)
        if not trials:
            return
        if self.workers == 1:
            try:
                for trial in trials:
                    if on_result(run_trial(job, trial, "local")):
                        break
            finally:
                close_controllers(job)
            return
        self._run_processes(job, trials, on_result)

    def _run_processes(self, job: Job, trials: list[Trial], on_result: Callable[[TrialOutcome], bool | None]) -> None:
        global _FORK_JOB
        from multiprocessing.connection import wait

        n = max(1, min(self.workers, len(trials)))
        # small batches (about 8 per worker) keep the load even when episodes differ in length;
        # the results stream back per trial whatever the batch size
        size = max(1, min(32, math.ceil(len(trials) / (n * 8))))
        queue: deque[list[Trial]] = deque(trials[k:k + size] for k in range(0, len(trials), size))
        ctx = _mp_context()
        if job.factory is None and ctx.get_start_method() == "fork":
            _prewarm(job, trials[0].arm)
        deaths: dict[tuple[int, str, int], int] = {}
        workers: list[_Worker] = []
        counter = 0
        delivering = True

        def deliver(outcome: TrialOutcome) -> None:
            if delivering and on_result(outcome):
                queue.clear()  # stop: what the workers hold finishes, nothing new starts

        def start() -> _Worker:
            nonlocal counter
            counter += 1
            w = _Worker(ctx, f"process-{counter}", job)
            workers.append(w)
            for _ in range(2):  # one batch running, one waiting in the pipe: no idle gap between batches
                if queue:
                    w.give(queue.popleft())
            return w

        def receive(w: _Worker) -> bool:
            """Read one message; False when the worker's end is closed."""
            try:
                outcome: TrialOutcome = w.conn.recv()
            except (EOFError, OSError):
                return False
            w.finished(outcome.trial.key)
            deliver(outcome)
            if len(w.batches) < 2 and queue:
                w.give(queue.popleft())
            return True

        _FORK_JOB = job
        try:
            for _ in range(n):
                start()
            while any(w.batches for w in workers) or queue:
                conns = {w.conn: w for w in workers}
                sentinels = {w.process.sentinel: w for w in workers}
                for ready in wait(list(conns) + list(sentinels)):
                    w = conns.get(ready) or sentinels[ready]
                    if w not in workers:
                        continue
                    if ready is w.conn and receive(w):
                        continue
                    # the worker died: read what it sent before, then rerun what it had not finished
                    while w.conn.poll(0) and receive(w):
                        pass
                    w.process.join()
                    workers.remove(w)
                    w.conn.close()
                    lost = w.unfinished()
                    if lost:
                        suspect = lost[0]  # the trial it was running
                        deaths[suspect.key] = deaths.get(suspect.key, 0) + 1
                        if deaths[suspect.key] >= MAX_WORKER_DEATHS:
                            code = w.process.exitcode
                            deliver(TrialOutcome(suspect, None, error={
                                "type": "WorkerDied",
                                "message": f"the worker process died (exit code {code}) running this trial, "
                                           f"{deaths[suspect.key]} times",
                                "input_error": False, "traceback": ""}, worker=w.name))
                            lost = lost[1:]
                        if lost:
                            queue.appendleft(lost)
                    if queue:
                        start()
        except BaseException:
            delivering_error = sys.exc_info()[1]
            # an exception from on_result stops delivery; an interruption keeps delivering
            # what the workers already finished
            delivering = isinstance(delivering_error, KeyboardInterrupt)
            queue.clear()
            self._stop(workers, receive)
            raise
        finally:
            _FORK_JOB = None
            for w in workers:
                try:
                    w.conn.send(None)
                except OSError:
                    pass
            for w in workers:
                w.process.join(timeout=STOP_GRACE_S)
                if w.process.is_alive():
                    w.process.kill()
                    w.process.join()
                w.conn.close()

    @staticmethod
    def _stop(workers: list[_Worker], receive: Callable[[_Worker], bool]) -> None:
        """SIGTERM every worker, read the trials they had already sent, kill stragglers."""
        from multiprocessing.connection import wait

        for w in workers:
            if w.process.is_alive():
                w.process.terminate()
        deadline = time.monotonic() + STOP_GRACE_S
        open_conns = {w.conn: w for w in workers}
        while open_conns and time.monotonic() < deadline:
            for conn in wait(list(open_conns), timeout=max(0.0, deadline - time.monotonic())):
                w = open_conns[conn]
                try:
                    if not receive(w):
                        del open_conns[conn]
                except BaseException:  # noqa: BLE001 - stopping: a failing delivery ends reading
                    del open_conns[conn]
        for w in workers:
            if w.process.is_alive():
                w.process.kill()
        workers_left = list(workers)
        for w in workers_left:
            w.process.join()
            while True:  # whole messages sent before the kill are still in the pipe
                try:
                    if not w.conn.poll(0) or not receive(w):
                        break
                except BaseException:  # noqa: BLE001 - a half message from a killed worker
                    break
        workers.clear()
        for w in workers_left:
            workers.append(w)  # closed by the caller's finally


def _prewarm(job: Job, arm: str) -> None:
    """Load the plugins and modules a controller needs once, in this process, before the
    workers fork: they inherit them instead of importing everything again each. Building
    one arm's controller for the first point does it (and reports bad input before any
    worker starts); the other arms' engines are built in the workers, so few inference
    library threads exist in this process when it forks."""
    from . import experiment

    first = next(iter(job.scenarios.values()))
    _close(experiment._default_factory(first, arm))


# -- Dask -----------------------------------------------------------------------------------

#: seconds to wait for a scheduler connection and for at least one worker
DASK_CONNECT_TIMEOUT_S = 20.0
#: seconds the client and a LocalCluster get to close
DASK_CLOSE_TIMEOUT_S = 2.0


def _dask_batch(job: Job, trials: Sequence[Trial]) -> list[TrialOutcome]:
    """A Dask task: run ``trials`` on this worker (its controllers are cached across tasks)."""
    try:
        from distributed import get_worker

        name = get_worker().address
    except (ImportError, ValueError):  # pragma: no cover - run outside a worker
        name = "dask"
    return [run_trial(job, t, name) for t in trials]


def _dask_warm() -> None:
    """Run on every worker at start-up: import the control loop and load the plugins once
    (a fresh worker process spends seconds on it), so the run does not pay for it."""
    from . import control  # noqa: F401 - imported for its side effect: the modules are loaded
    from .plugins import get_host

    get_host()
    _limit_threads()


def _dask_check(job: Job, arms: Sequence[str]) -> dict[str, Any] | None:
    """Run on every worker before the trials: build the first point's controllers (the
    plugins and model files the scenario names must be there). ``None`` when all is well."""
    first = next(iter(job.scenarios))
    for arm in arms:
        try:
            _controller(job, first, arm)
        except Exception as exc:  # noqa: BLE001 - reported by the client, naming the worker
            return _describe(exc)
    return None


def _completed(finished: Any) -> Any:
    """Futures as they complete, polled: a blocking wait for the next one would hold off
    Ctrl-C until a batch ends (seconds), a short sleep does not."""
    while not finished.is_empty():
        batch = finished.next_batch(block=False)
        if not batch:
            time.sleep(0.05)
        yield from batch


class DaskExecutor(Executor):
    """Trials on a Dask cluster: a LocalCluster of ``workers`` processes, or ``scheduler``."""

    name = "dask"

    def __init__(self, scheduler: str | None = None, workers: int | None = None,
                 task_trials: int | None = None, cluster_options: Mapping[str, Any] | None = None) -> None:
        self.scheduler = scheduler
        self.requested = int(workers) if workers else None
        self.workers = self.requested or (os.cpu_count() or 1)
        self.task_trials = task_trials
        self.cluster_options = dict(cluster_options or {})
        self.client: Any = None
        self.cluster: Any = None
        self._worker_pids: list[int] = []  # a LocalCluster's worker processes (ours to kill)

    def describe(self) -> str:
        where = self.scheduler or "a LocalCluster"
        return f"dask on {where} ({self.workers} worker{'s' if self.workers != 1 else ''})"

    def start(self) -> None:
        if self.client is not None:
            return
        try:
            import distributed
        except ImportError:
            raise InputError("--executor dask needs Dask: pip install 'bayesarb[dask]'",
                             key_path="executor") from None
        started = time.perf_counter()
        import logging

        if self.scheduler is None:
            import dask

            # the workers' statistical profiler samples every thread's stack 100 times a
            # second: a cost on every trial, for a dashboard a LocalCluster here never shows
            dask.config.set({"distributed.worker.profile.enabled": False})
            options = {"n_workers": self.workers, "threads_per_worker": 1, "processes": True,
                       "dashboard_address": ":0", "silence_logs": logging.ERROR}
            options.update(self.cluster_options)
            # the worker processes start with Ctrl-C ignored (a disposition they inherit):
            # it is the client's to handle, which stops and closes the cluster
            previous = signal.signal(signal.SIGINT, signal.SIG_IGN)
            try:
                self.cluster = distributed.LocalCluster(**options)
            finally:
                signal.signal(signal.SIGINT, previous)
            self.client = distributed.Client(self.cluster)
            self._worker_pids = list(self.client.run(os.getpid).values())
        else:
            try:
                self.client = distributed.Client(self.scheduler, timeout=DASK_CONNECT_TIMEOUT_S)
            except (OSError, TimeoutError) as exc:
                raise InputError(f"cannot reach the Dask scheduler at {self.scheduler}: {exc}",
                                 key_path="scheduler") from None
            try:
                self.client.wait_for_workers(1, timeout=DASK_CONNECT_TIMEOUT_S)
            except (TimeoutError, distributed.TimeoutError if hasattr(distributed, "TimeoutError") else TimeoutError):
                self.close()
                raise InputError(f"no Dask worker joined the scheduler at {self.scheduler} within "
                                 f"{DASK_CONNECT_TIMEOUT_S:.0f} s (start some with: dask worker {self.scheduler})",
                                 key_path="scheduler") from None
            self.workers = len(self.client.scheduler_info().get("workers", {})) or 1
        try:
            self.client.run(_dask_warm)
        except Exception:  # noqa: BLE001 - a worker that cannot import bayesarb is named by the check in run()
            pass
        self.startup_s = time.perf_counter() - started

    def _stop_local_workers(self) -> None:
        """Interrupted: kill the LocalCluster's worker processes (a running task cannot be
        interrupted, and closing would wait for it). An external cluster is left alone."""
        for pid in self._worker_pids:
            try:
                os.kill(pid, signal.SIGKILL)
            except OSError:
                pass
        self._worker_pids = []

    def close(self) -> None:
        for thing in (self.client, self.cluster):
            if thing is not None:
                try:
                    thing.close(timeout=DASK_CLOSE_TIMEOUT_S)
                except Exception:  # noqa: BLE001 - shutting down anyway
                    pass
        self.client = self.cluster = None

    def _check_workers(self, job: Job, arms: Sequence[str]) -> None:
        hint = ("every worker needs the project, the plugins the scenario names and the scenario's "
                "files at the same paths (docs/scaling.md)")
        try:
            problems = self.client.run(_dask_check, job, list(arms), on_error="return")
        except Exception as exc:  # noqa: BLE001 - the message names what the workers lack
            raise InputError(f"the Dask workers cannot run bayesarb: {type(exc).__name__}: {exc}; {hint}") from None
        for address, problem in sorted(problems.items()):
            if isinstance(problem, BaseException):
                raise InputError(f"Dask worker {address} cannot run bayesarb: {type(problem).__name__}: "
                                 f"{problem}; {hint}")
            if problem is not None:
                raise InputError(f"Dask worker {address}: {problem['message']}; {hint}")

    def run(self, job: Job, trials: Sequence[Trial], on_result: Callable[[TrialOutcome], bool | None]) -> None:
        trials = list(trials)
        if not trials:
            return
        self.start()
        from distributed import as_completed

        client = self.client
        arms = sorted({t.arm for t in trials})
        if job.factory is None:
            # the scenario's own problems, found here, name its file and key without blaming a worker
            from . import experiment

            first = next(iter(job.scenarios.values()))
            for arm in arms:
                _close(experiment._default_factory(first, arm))
        self._check_workers(job, arms)
        job_future = client.scatter(job, broadcast=True, hash=False)
        size = self.task_trials or max(1, min(DASK_TASK_TRIALS, math.ceil(len(trials) / (self.workers * 8))))
        batches = [trials[k:k + size] for k in range(0, len(trials), size)]
        futures = [client.submit(_dask_batch, job_future, b, pure=False, key=f"bayesarb-trials-{job.id}-{k}")
                   for k, b in enumerate(batches)]
        try:
            stopping = False
            for future in _completed(as_completed(futures)):
                if stopping and not future.done():
                    continue
                try:
                    outcomes = future.result()
                except Exception as exc:  # noqa: BLE001 - the task itself failed (unpicklable, killed)
                    if stopping:
                        continue
                    raise InputError(f"a Dask task failed: {type(exc).__name__}: {exc}; every worker needs the "
                                     "project and the plugins the scenario names (docs/scaling.md)") from None
                for outcome in outcomes:
                    if on_result(outcome) and not stopping:
                        stopping = True
                        # stop: batches not yet running are cancelled, running ones finish
                        running = {k for keys in client.processing().values() for k in keys}
                        client.cancel([f for f in futures if not f.done() and f.key not in running])
        except KeyboardInterrupt:
            self._stop_local_workers()
            raise
        finally:
            client.cancel(futures + [job_future], force=True)


# -- progress -------------------------------------------------------------------------------


class Progress:
    """A progress bar on stderr (trials done, rate, time left) and the cost at the end.

    ``busy`` adds up the trials' own durations; the parallel efficiency is that busy time
    over (wall time × workers): 1.0 when every worker computed trials all the time.
    """

    def __init__(self, total: int, done: int = 0, label: str = "", enabled: bool = True) -> None:
        self.total, self.initial = int(total), int(done)
        self.count = 0
        self.busy = 0.0
        self.started = time.perf_counter()
        self.bar = None
        if enabled:
            from tqdm import tqdm

            # disable=None turns the bar off by itself when stderr is not a terminal
            self.bar = tqdm(total=self.total, initial=self.initial, desc=label, unit="trial", file=sys.stderr,
                            disable=None, leave=False, smoothing=0.1)

    def update(self, outcome: TrialOutcome) -> None:
        self.count += 1
        self.busy += outcome.duration_s
        if self.bar is not None:
            self.bar.update(1)

    def close(self) -> None:
        if self.bar is not None:
            self.bar.close()
            self.bar = None

    @property
    def wall_s(self) -> float:
        return time.perf_counter() - self.started

    def cost(self, workers: int) -> dict[str, Any]:
        """Trials this run, wall time, trials per second and parallel efficiency (a
        summary's numbers, to which the caller adds the executor's name)."""
        wall = max(self.wall_s, 1e-9)
        return {"trials": self.count, "wall_time_s": round(wall, 3), "trials_per_s": round(self.count / wall, 3),
                "busy_s": round(self.busy, 3), "workers": int(workers),
                "parallel_efficiency": round(self.busy / (wall * max(1, workers)), 3)}
