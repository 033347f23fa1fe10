"""Outcome of one NMPC update: the statuses of the SQP loop, in one place."""

from __future__ import annotations

from enum import Enum

__all__ = ["NmpcStatus", "RELAXED_SUFFIX"]

#: Appended to the status label when a QP of the update was solved without its state-bound rows.
RELAXED_SUFFIX = "_relaxed"


class NmpcStatus(str, Enum):
    """How the SQP loop of one update ended (the values are the strings written to JSON).

    SOLVED: the termination value (12) reached epsilon.
    MAX_ITERATIONS: N_s QPs were solved without reaching epsilon; the last iterate is the plan.
    QP_FAILED_FALLBACK: the first QP failed (also its backup and relaxed retries): the plan is the previous
        solution shifted by the elapsed samples.
    QP_FAILED_PARTIAL: a later QP failed: the last good iterate is the plan.
    """

    SOLVED = "solved"
    MAX_ITERATIONS = "max_iterations"
    QP_FAILED_FALLBACK = "qp_failed_fallback"
    QP_FAILED_PARTIAL = "qp_failed_partial"

    def __str__(self) -> str:
        return self.value

    @property
    def qp_failed(self) -> bool:
        """True when a QP of the update failed for good (fallback or partial)."""
        return self in (NmpcStatus.QP_FAILED_FALLBACK, NmpcStatus.QP_FAILED_PARTIAL)
