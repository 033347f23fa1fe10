"""Closed-loop runs in the workers of the max-push search and the gate are repeatable to the last bit
(scenarios.workers): a fixed hash seed and no address randomisation in each fresh process."""

from __future__ import annotations

import os
import sys

import pytest

from scenarios import Experiment, run_experiment
from scenarios.workers import HASH_SEED, address_randomisation_off, run_pool
from sim.push import Push

PUSH = Push(force_N=120.0, direction_deg=90.0, time_s=1.0, duration_s=0.1)
"""A lateral push inside a short run: contacts and a push amplify any round-off difference."""


def _final_state(duration_s: float) -> list[float]:
    result = run_experiment(Experiment("push", push=PUSH, duration_s=duration_s, record_series=False))
    return [*result.loop.com_final.tolist(), result.loop.torque.max_torque_step_Nm, result.nmpc.max_cop_slack_m]


def _worker_settings() -> tuple[str | None, bool]:
    return os.environ.get("PYTHONHASHSEED"), address_randomisation_off()


def test_workers_start_under_the_fixed_hash_seed_without_address_randomisation():
    parent = address_randomisation_off()
    with run_pool(1) as pool:
        hash_seed, fixed_layout = pool.submit(_worker_settings).result()
    assert hash_seed == os.environ.get("PYTHONHASHSEED", HASH_SEED)
    assert fixed_layout == sys.platform.startswith("linux")
    assert address_randomisation_off() == parent  # the parent's persona is restored


def _parent_pid() -> int:
    return os.getppid()


def test_workers_are_forked_from_the_preloaded_fork_server():
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork server on this platform: the workers are spawned")
    with run_pool(2) as pool:
        parents = {pool.submit(_parent_pid).result() for _ in range(3)}
    assert len(parents) == 1 and os.getpid() not in parents  # one server, not this process


def _loaded_kernel_signatures() -> tuple[int, int]:
    from controller.tasks.base import write_tracking_terms
    from planner.constraints.cop import _cop_rows

    return len(_cop_rows.signatures), len(write_tracking_terms.signatures)


def test_workers_start_with_the_compiled_kernels_loaded():
    """The fork server loaded the compiled kernels (planner.warm_up, controller.warm_up): no worker loads them
    again."""
    import multiprocessing

    if "forkserver" not in multiprocessing.get_all_start_methods():
        pytest.skip("no fork server on this platform: the workers are spawned")
    with run_pool(1) as pool:
        assert min(pool.submit(_loaded_kernel_signatures).result()) >= 1


@pytest.mark.slow
def test_the_same_run_in_fresh_workers_ends_bit_for_bit_equal():
    with run_pool(2) as pool:
        finals = list(pool.map(_final_state, [2.0] * 4))
    assert all(final == finals[0] for final in finals)  # exact: with address randomisation half of them differ
