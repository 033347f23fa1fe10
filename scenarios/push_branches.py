"""Max-push trials that share the run up to their push: simulate it once per search, fork it once per force.

Every trial of a search runs the same experiment but for the push's force, and nothing before the push depends on
the force. So a *branch server*, a worker process started like the others (:mod:`scenarios.workers`: fresh, fixed
hash seed, no address randomisation), runs the experiment until the first tick of its push
(:class:`sim.closed_loop.LoopPause`) and waits there. For each force asked it forks a child (``os.fork``, Linux
and macOS), which applies that push and finishes the run, judges it and sends the verdict back. Each child starts
from the same memory image, so a trial is as repeatable as in a fresh worker; and the stretch before the push
(2.4 s of the 6.5-10 s of a trial, most of a trial that falls) runs once instead of once per force; once, too,
for searches that differ only in the push's direction (the gate's forward and left searches, a push map's
directions at one phase).

:class:`PushBranchExecutor` is the executor of the max-push searches and of the gate: it sends the calls of
:func:`scenarios.max_push.push_trial` (also wrapped in :func:`timed`) to branch servers, one or more per search
(as many as its trials run at once), and every other call to the process pool it wraps; a trial without a push
(0 N) runs whole there, once for all searches whose runs differ only in the push. Where ``os.fork`` is missing it
sends everything to the pool.
"""

from __future__ import annotations

import contextlib
import os
import signal
import threading
import time
import traceback
from collections import OrderedDict
from collections.abc import Callable, Iterator
from concurrent.futures import Executor, Future, ThreadPoolExecutor
from dataclasses import replace
from multiprocessing.connection import Connection
from typing import Any

from scenarios.errors import ConfigError
from scenarios.experiment import Experiment
from scenarios.max_push import MaxPushQuery, Trial, push_trial
from scenarios.workers import repeatable_starts, run_pool, worker_context
from sim.push import Push

CAN_FORK = hasattr(os, "fork")
"""Whether branch servers can run here (else every trial runs whole in a pool worker)."""
MAX_IDLE_SERVERS = 16
"""Idle branch servers kept before the least recently used one is closed (each holds a paused run: about 90 MB
resident, 55 MB of it its own). Searches whose runs differ only in the push (its force, direction or body)
share servers: a push map of 8 directions x 4 phases needs 4 (8 with two trials at once)."""
_START_LOCK = threading.Lock()
"""Held while a server starts (the executor's threads start them)."""
_CHILD_SENT_ERROR = 3
"""Exit status of a child that sent an error instead of a verdict."""


def timed(function: Callable[..., Any], *args: Any) -> tuple[Any, float]:
    """``function(*args)`` and its wall time [s] (in the worker, or around a branch server's answer)."""
    start = time.perf_counter()
    value = function(*args)
    return value, time.perf_counter() - start


def _trial_of(result: Any, push: Push) -> Trial:
    """The trial of a finished run (what a branch child sends back)."""
    return Trial(push.force_N, result.verdict, result.verdict_reason)


class _Brancher:
    """The fork point of a branch server: waits for pushes, forks a child per push; the child returns it."""

    def __init__(self, connection: Connection) -> None:
        self.connection = connection
        self.push: Push | None = None  # set in a child: the push it goes on with

    def __call__(self) -> Push:
        while True:
            try:
                push = self.connection.recv()
            except EOFError:
                os._exit(0)  # the executor has gone
            if push is None:
                os._exit(0)
            pid = os.fork()
            if pid == 0:
                self.push = push
                return push
            _, status = os.waitpid(pid, 0)
            if os.waitstatus_to_exitcode(status) not in (0, _CHILD_SENT_ERROR):
                self.connection.send(("error", f"the {push.force_N:g} N trial ended without a verdict "
                                               f"(exit code {os.waitstatus_to_exitcode(status)})"))


def serve(experiment: Experiment, connection: Connection,
          summarise: Callable[[Any, Push], Any] = _trial_of) -> None:
    """A branch server (a worker's entry point): run ``experiment`` up to its push, then answer each push
    received on ``connection`` with ``("trial", summarise(result, push))`` of the run with that push, or
    ``("error", text)``; ``None`` ends it. A run that ends before its push gives every push its result."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
    brancher = _Brancher(connection)
    try:
        from scenarios.run import run_experiment

        result = run_experiment(experiment, at_push=brancher)
        answer: tuple[str, Any] | None = None
    except BaseException as error:  # noqa: BLE001 - handed to the executor
        if brancher.push is not None:
            try:
                connection.send(("error", "".join(traceback.format_exception(error))))
            finally:
                os._exit(_CHILD_SENT_ERROR)
        answer = ("error", "".join(traceback.format_exception(error)))
    if brancher.push is not None:  # a child: its trial is done
        try:
            connection.send(("trial", summarise(result, brancher.push)))
        finally:
            os._exit(0)  # never back into the worker's own exit path (the server owns it)
    # the run ended before its push (or failed): the same for every push
    while (push := _receive(connection)) is not None:
        connection.send(answer if answer is not None else ("trial", summarise(result, push)))


def _receive(connection: Connection) -> Any:
    try:
        return connection.recv()
    except EOFError:
        return None


class BranchError(RuntimeError):
    """A trial of a branch server failed (the worker's traceback is the message)."""


class BranchServer:
    """A branch server process of ``experiment`` and its connection (one trial at a time).

    Args:
        experiment: the run to share; its push's force is replaced by each trial's.
        summarise: what a child sends back, from its result and push (module level: it is pickled).
    """

    def __init__(self, experiment: Experiment, summarise: Callable[[Any, Push], Any] = _trial_of) -> None:
        if experiment.push is None:
            raise ConfigError("a branch server needs an experiment with a push")
        context = worker_context()
        self.connection, theirs = context.Pipe()
        with _START_LOCK, repeatable_starts():  # the persona is per process: one start at a time
            self.process = context.Process(target=serve, args=(experiment, theirs, summarise), daemon=True)
            self.process.start()
        theirs.close()

    def run(self, push: Push) -> Any:
        """The summary of the run with ``push`` instead of the experiment's."""
        self.connection.send(push)
        try:
            kind, value = self.connection.recv()
        except EOFError:
            raise BranchError(f"the branch server ended before the {push.force_N:g} N trial "
                              f"(exit code {self.process.exitcode})") from None
        if kind == "error":
            raise BranchError(value)
        return value

    def close(self) -> None:
        with contextlib.suppress(OSError):
            self.connection.send(None)
        self.connection.close()
        self.process.join(timeout=5.0)
        if self.process.is_alive():
            self.process.terminate()
            self.process.join()


class PushBranchExecutor(Executor):
    """Runs max-push trials on branch servers, at most ``processes`` at once, and everything else on ``inner``.

    Args:
        processes: trials run at once (the cores).
        inner: where the other calls run (a :func:`scenarios.workers.run_pool`).
    """

    def __init__(self, processes: int, inner: Executor) -> None:
        self.inner = inner
        self._threads = ThreadPoolExecutor(max_workers=processes, thread_name_prefix="push-branch")
        self._lock = threading.Lock()
        self._idle: OrderedDict[int, tuple[Any, BranchServer]] = OrderedDict()
        self._max_idle = MAX_IDLE_SERVERS
        self._without_push: dict[Any, Future] = {}

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        wrapped = fn is timed and args and args[0] is push_trial
        call = args[1:] if wrapped else args
        if not kwargs and (fn is push_trial or wrapped) and len(call) == 2 and isinstance(call[0], MaxPushQuery):
            query, force = call
            return self._threads.submit(self._timed_trial if wrapped else self._trial, query, float(force))
        return self.inner.submit(fn, *args, **kwargs)

    def _timed_trial(self, query: MaxPushQuery, force_N: float) -> tuple[Trial, float]:
        return timed(self._trial, query, force_N)

    def _trial(self, query: MaxPushQuery, force_N: float) -> Trial:
        from scenarios.run import resolve_for_robot

        experiment = query.experiment(force_N)
        resolved = resolve_for_robot(experiment)  # a force the run would refuse is refused here, the same way
        # the run but for its push (force, direction, body): what searches that differ only in the push share
        without_push = replace(resolved, push=None, experiment=replace(experiment, push=None))
        if resolved.push is None:  # no push (0 N): nothing to branch, the whole run is shared
            with self._lock:
                future = self._without_push.get(without_push)
                if future is None:
                    future = self._without_push[without_push] = self.inner.submit(push_trial, query, force_N)
            return future.result()
        before_push = (without_push, resolved.push.time_s)  # the run up to its push, and when the push starts
        server = self._take(before_push, experiment)
        try:
            trial = server.run(resolved.push)
        except BaseException:
            server.close()
            raise
        self._give_back(before_push, server)
        return trial

    def _take(self, before_push: Any, experiment: Experiment) -> BranchServer:
        """An idle server whose run is ``before_push`` up to its push, or a new one of ``experiment``."""
        with self._lock:
            for key, (idle_before_push, server) in self._idle.items():
                if idle_before_push == before_push:
                    del self._idle[key]
                    return server
        return BranchServer(experiment)

    def _give_back(self, before_push: Any, server: BranchServer) -> None:
        with self._lock:
            self._idle[id(server)] = (before_push, server)
            excess = [self._idle.popitem(last=False)[1][1] for _ in range(len(self._idle) - self._max_idle)]
        for old in excess:
            old.close()

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        self._threads.shutdown(wait=wait, cancel_futures=cancel_futures)
        with self._lock:
            servers = [server for _, server in self._idle.values()]
            self._idle.clear()
        for server in servers:
            server.close()


@contextlib.contextmanager
def trial_pool(processes: int) -> Iterator[Executor]:
    """The executor of max-push searches and the gate: trials on branch servers (where ``os.fork`` exists),
    the rest on a :func:`scenarios.workers.run_pool` of ``processes`` workers."""
    with run_pool(processes) as pool:
        if not CAN_FORK:
            yield pool
            return
        executor = PushBranchExecutor(processes, pool)
        try:
            yield executor
        finally:
            executor.shutdown()
