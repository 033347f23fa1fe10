"""NMPC statuses (planner/status.py): the strings written to JSON, and which ones are failures."""

from __future__ import annotations

import json

from planner import NmpcStatus


def test_status_values_are_the_json_strings() -> None:
    assert [s.value for s in NmpcStatus] == ["solved", "max_iterations", "qp_failed_fallback", "qp_failed_partial"]
    assert NmpcStatus("qp_failed_partial") is NmpcStatus.QP_FAILED_PARTIAL
    assert str(NmpcStatus.SOLVED) == "solved" and f"{NmpcStatus.MAX_ITERATIONS}" == "max_iterations"
    assert json.dumps({NmpcStatus.SOLVED: [NmpcStatus.QP_FAILED_FALLBACK]}) == '{"solved": ["qp_failed_fallback"]}'


def test_only_the_qp_failures_are_failures() -> None:
    assert [s for s in NmpcStatus if s.qp_failed] == [NmpcStatus.QP_FAILED_FALLBACK, NmpcStatus.QP_FAILED_PARTIAL]
