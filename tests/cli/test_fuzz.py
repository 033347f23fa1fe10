"""A seeded subset of the command-line fuzz harness (benchmarks/fuzz.py): no crash, no NaN, every run a verdict or
a refused input."""

from __future__ import annotations

import importlib.util
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[2]


def _fuzz_module():
    spec = importlib.util.spec_from_file_location("fuzz", ROOT / "benchmarks" / "fuzz.py")
    module = importlib.util.module_from_spec(spec)
    sys.modules[spec.name] = module  # dataclasses look their module up
    spec.loader.exec_module(module)
    return module


@pytest.mark.slow
def test_twenty_random_runs_end_in_a_verdict_or_a_refusal():
    summary = _fuzz_module().fuzz(runs=20, seed=1, jobs=2, max_duration=1.5)
    assert summary["crashes"] == 0, summary["crash_commands"]
    assert summary["nan_results"] == 0, summary["crash_commands"]
    completed = sum(summary["verdicts"].values())
    assert completed + summary["refused"] == 20
    assert completed >= 5 and summary["refused"] >= 3  # seed 1 draws both kinds (measured: 13 runs, 7 refusals)


def test_the_draws_are_seeded():
    fuzz = _fuzz_module()
    import numpy as np

    def draws(seed: int) -> list:
        rng = np.random.default_rng(seed)
        return [fuzz.draw(rng, 2.0) for _ in range(8)]

    assert draws(4) == draws(4)
    assert draws(4) != draws(5)
    assert len(set(draws(4))) > 1
