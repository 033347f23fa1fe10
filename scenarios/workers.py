"""Worker processes for closed-loop runs: one fresh process per run, started so that the same run gives the same
result to the last bit.

Why a run can differ at all: numpy's, Eigen's and BLAS's vectorised loops round differently on differently aligned
data, and stepping on contacts amplifies that 1e-15 to about 0.1 mm within a second (enough to flip a push within
a few newtons of the limit). Two things make the alignment of a fresh process vary from one start to the next,
and the workers fix both:

* the hash seed: Python randomises string hashes per process, which reorders sets and dicts keyed by strings and
  so the allocations; the workers get ``PYTHONHASHSEED`` = :data:`HASH_SEED` (unless the user set one);
* address-space layout randomisation: on Linux the workers are started without it (``personality(2)``'s
  ``ADDR_NO_RANDOMIZE``, what ``setarch -R`` does), so the stack and the libraries sit at the same addresses.

Measured on a push run: with neither, every start differs; with the hash seed alone, about half do; with both,
none (``tests/scenarios/test_reproducibility.py``). One run per worker also keeps a verdict independent of what the
worker ran before. Elsewhere (another OS, an in-process run) runs agree to round-off only. The trials of a max-push
search fork from one such worker paused at their push (:mod:`scenarios.push_branches`): each starts from the same
memory image, and ends bit for bit as the whole run in a fresh worker does.

The workers are forked from a fork server (Linux), itself started fresh under the same two settings, that has
imported the simulation stack once and loaded the NMPC's compiled kernels (:data:`PRELOADED_MODULES`): a worker
then starts in milliseconds instead of the second or two of a spawned interpreter importing MuJoCo, Pinocchio
and ProxQP and loading the kernels, and every worker starts from
the same memory image, so runs stay repeatable to the last bit. Where there is no fork server, workers are spawned.
"""

from __future__ import annotations

import contextlib
import ctypes
import multiprocessing
import os
import signal
import sys
from collections.abc import Iterator
from concurrent.futures import ProcessPoolExecutor

PRELOADED_MODULES = ("scenarios.preload",)
"""Modules the fork server imports once for all its workers (the closed loop and everything below it, and the
NMPC's compiled kernels loaded)."""
HASH_SEED = "0"
"""The hash seed given to the workers."""
ADDR_NO_RANDOMIZE = 0x0040000
"""Linux personality flag: no address-space layout randomisation (``<sys/personality.h>``)."""
_QUERY_PERSONALITY = 0xFFFFFFFF
"""``personality(2)`` argument that reads the persona without changing it."""


def _personality(persona: int) -> int:
    """``personality(2)``: set the persona of the images this process executes from now on (-1 on failure)."""
    libc = ctypes.CDLL(None, use_errno=True)
    libc.personality.argtypes = [ctypes.c_ulong]
    return int(libc.personality(persona))


@contextlib.contextmanager
def without_address_randomisation() -> Iterator[bool]:
    """Processes started inside the block run without address randomisation (Linux; elsewhere nothing changes).
    Yields whether it is off."""
    if not sys.platform.startswith("linux"):
        yield False
        return
    current = _personality(_QUERY_PERSONALITY)
    if current == -1 or current & ADDR_NO_RANDOMIZE:
        yield current != -1
        return
    changed = _personality(current | ADDR_NO_RANDOMIZE) != -1
    try:
        yield changed
    finally:
        if changed:
            _personality(current)


@contextlib.contextmanager
def repeatable_starts() -> Iterator[None]:
    """Worker processes started inside the block (and the fork server, if it starts then) get the fixed hash seed
    (unless the user set one) and no address randomisation."""
    os.environ.setdefault("PYTHONHASHSEED", HASH_SEED)
    with without_address_randomisation():
        yield


@contextlib.contextmanager
def run_pool(processes: int) -> Iterator[ProcessPoolExecutor]:
    """A pool of ``processes`` workers, each running one task then exiting, started fresh (spawn) under the fixed
    hash seed and without address randomisation, deaf to Ctrl-C (the parent stops the work)."""
    with repeatable_starts():
        with ProcessPoolExecutor(max_workers=processes, max_tasks_per_child=1, mp_context=worker_context(),
                                 initializer=_ignore_interrupts) as pool:
            yield pool


def worker_context() -> multiprocessing.context.BaseContext:
    """The start method of the workers: a fork server preloaded with :data:`PRELOADED_MODULES` where the
    platform has one, else spawn. The fork server starts with the first worker, so it inherits the hash seed
    and the personality in force then (:func:`run_pool` sets both)."""
    if "forkserver" not in multiprocessing.get_all_start_methods():
        return multiprocessing.get_context("spawn")
    context = multiprocessing.get_context("forkserver")
    context.set_forkserver_preload(list(PRELOADED_MODULES))
    return context


def address_randomisation_off() -> bool:
    """Whether this process runs without address randomisation (a worker of :func:`run_pool` on Linux)."""
    if not sys.platform.startswith("linux"):
        return False
    current = _personality(_QUERY_PERSONALITY)
    return current != -1 and bool(current & ADDR_NO_RANDOMIZE)


def _ignore_interrupts() -> None:
    """Worker initialiser: Ctrl-C goes to the parent, which ends the work between tasks."""
    signal.signal(signal.SIGINT, signal.SIG_IGN)
