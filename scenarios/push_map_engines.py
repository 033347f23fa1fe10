"""Where a push map's trials run: an :class:`concurrent.futures.Executor` per engine.

* ``local``: :func:`scenarios.push_branches.trial_pool`: each search's trials forked from one run paused at its
  push, itself a fresh process under the fixed hash seed and without address randomisation (what makes a verdict
  repeatable to the last bit), other calls in such fresh processes;
* ``ray``: Ray tasks, each in a fresh worker (``max_calls=1``) under the same hash seed (``runtime_env``); a local
  Ray (the default) is started without address randomisation, so its workers inherit it. An existing cluster
  (``ray_address``) should be started the same way (``setarch -R ray start ...``, docs/push_map.md).

Ray is an optional extra: :func:`check_engine` refuses ``ray`` in one line naming the extra when it is missing.
"""

from __future__ import annotations

import contextlib
import threading
from collections.abc import Callable, Iterator
from concurrent.futures import CancelledError, Executor, Future
from typing import Any

from scenarios.errors import ConfigError
from scenarios.workers import HASH_SEED, without_address_randomisation

ENGINES = ("local", "ray")
"""The engines a push map runs on."""
RAY_INSTALL_HINT = 'pip install -e ".[ray]"'
"""How to install the Ray extra."""
RAY_TASK_CPUS = 1
"""Cores one trial takes (a closed-loop run is single-threaded)."""


def _import_ray() -> Any:
    import ray

    return ray


def check_engine(engine: str, ray_address: str | None = None) -> None:
    """Refuse an unknown engine, a Ray address without Ray, or Ray not installed (ConfigError, one line)."""
    if engine not in ENGINES:
        raise ConfigError(f"unknown engine {engine!r}; choose one of {', '.join(ENGINES)}")
    if ray_address is not None and engine != "ray":
        raise ConfigError("--ray-address applies to --engine ray only")
    if engine == "ray":
        try:
            _import_ray()
        except ImportError:
            raise ConfigError(f"--engine ray needs the ray extra: {RAY_INSTALL_HINT}") from None


def _call(function: Callable[..., Any], *args: Any) -> Any:
    """The body of a Ray task: one trial."""
    return function(*args)


class _RayFuture(Future):
    """A future on a Ray task: cancelling it before it settles cancels the task."""

    def __init__(self, ray: Any, reference: Any) -> None:
        super().__init__()
        self._ray, self._reference = ray, reference

    def cancel(self) -> bool:
        if not super().cancel():
            return False
        with contextlib.suppress(Exception):  # the task may have ended meanwhile
            self._ray.cancel(self._reference)
        return True

    def settle(self, source: Future) -> None:
        """Copy the outcome of Ray's own future of the task (unless this one was cancelled)."""
        if not self.set_running_or_notify_cancel():
            return
        if source.cancelled():
            self.set_exception(CancelledError())
            return
        error = source.exception()
        if error is not None:
            self.set_exception(error)
        else:
            self.set_result(source.result())


class RayExecutor(Executor):
    """Submits each call as a Ray task in a fresh worker (``max_calls=1``), one core per task."""

    def __init__(self, ray: Any) -> None:
        self._ray = ray
        self._remote = ray.remote(max_calls=1, num_cpus=RAY_TASK_CPUS)(_call)
        self._lock = threading.Lock()

    def submit(self, fn, /, *args, **kwargs):  # type: ignore[override]
        if kwargs:
            raise TypeError("RayExecutor.submit takes positional arguments only")
        with self._lock:
            reference = self._remote.remote(fn, *args)
        future = _RayFuture(self._ray, reference)
        reference.future().add_done_callback(future.settle)
        return future

    def shutdown(self, wait: bool = True, *, cancel_futures: bool = False) -> None:
        pass  # the caller shuts Ray down


def _first_line(error: BaseException) -> str:
    return (str(error).strip().splitlines() or [type(error).__name__])[0]


@contextlib.contextmanager
def ray_executor(processes: int, address: str | None) -> Iterator[RayExecutor]:
    """Connect to Ray (a new local instance with ``processes`` cores when ``address`` is None, else the cluster at
    ``address``: ``auto`` or ``HOST:PORT``) with the workers' hash seed fixed, and shut it down afterwards."""
    ray = _import_ray()
    runtime_env = {"env_vars": {"PYTHONHASHSEED": HASH_SEED}}
    try:
        if address is None:
            with without_address_randomisation():
                ray.init(num_cpus=processes, runtime_env=runtime_env, include_dashboard=False,
                         log_to_driver=False, configure_logging=False)
        else:
            ray.init(address=address, runtime_env=runtime_env, log_to_driver=False, configure_logging=False)
    except Exception as error:  # noqa: BLE001 - Ray raises ConnectionError, RuntimeError, ValueError...
        where = f"--ray-address {address}" if address is not None else "--engine ray (local)"
        raise ConfigError(f"{where}: cannot start or reach Ray: {_first_line(error)}") from None
    try:
        yield RayExecutor(ray)
    finally:
        ray.shutdown()


@contextlib.contextmanager
def open_engine(engine: str, processes: int, ray_address: str | None = None) -> Iterator[Executor]:
    """The executor of ``engine`` with ``processes`` workers (local) or cores (local Ray)."""
    check_engine(engine, ray_address)
    if processes < 1:
        raise ConfigError(f"processes must be >= 1, got {processes!r}")
    if engine == "local":
        from scenarios.push_branches import trial_pool

        with trial_pool(processes) as pool:
            yield pool
    else:
        with ray_executor(processes, ray_address) as executor:
            yield executor
