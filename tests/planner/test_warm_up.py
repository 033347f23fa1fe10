"""planner.warm_up: the kernels are loaded once per process, by a throw-away NMPC."""

from __future__ import annotations

import numpy as np

from planner import warm_up
from planner.config import NmpcConfig
from planner.gait import GaitSchedule


def test_load_kernels_once_is_a_no_op_once_kernels_are_loaded(monkeypatch):
    calls = []
    monkeypatch.setattr(warm_up, "load_kernels", lambda *args: calls.append(args))
    monkeypatch.setattr(warm_up, "_loaded", True)
    warm_up.load_kernels_once(NmpcConfig.finite_feet(), GaitSchedule(), np.zeros((2, 3)))
    assert calls == []
    monkeypatch.setattr(warm_up, "_loaded", False)
    warm_up.load_kernels_once(NmpcConfig.finite_feet(), GaitSchedule(), np.zeros((2, 3)))
    assert len(calls) == 1


def test_the_warm_up_leaves_the_process_marked_loaded(monkeypatch):
    monkeypatch.setattr(warm_up, "_loaded", False)
    soles = np.array([[0.0, 0.0725, 0.0], [0.0, -0.0725, 0.0]])
    warm_up.load_kernels_once(NmpcConfig.finite_feet(), GaitSchedule(), soles, ("quadprog",))
    assert warm_up.kernels_loaded()
