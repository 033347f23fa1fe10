"""The dense QP solver behind the whole-body controller: a solver workspace created by the first solve, reused.

    minimise 1/2 x^T H x + g^T x   subject to  A x = b,  l <= C x <= u

The controller talks to a :class:`QpWorkspace` (two calls: solve the tick's QP, solve it again from a cold
start) and decides the retry itself (``WholeBodyController._solve``); tests and fault injection pass another
workspace to the controller's constructor. Two back-ends (``SolverConfig.backend``): :class:`DaqpWorkspace`
(DAQP's dual active set, the default, docs/tuning.md) and :class:`ProxQpWorkspace` (ProxQP dense, init once,
update after). Both report a :class:`QpStatus`; the solver's own status is in :attr:`QpResult.detail`.
"""

from __future__ import annotations

import time
from enum import Enum
from typing import NamedTuple, Protocol

import numpy as np
import proxsuite

from controller.config import SolverConfig

_WARM_GUESS = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
_COLD_GUESS = proxsuite.proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS


class QpStatus(Enum):
    """Outcome of a solve, whichever the back-end."""

    SOLVED = "solved"
    PRIMAL_INFEASIBLE = "primal_infeasible"
    DUAL_INFEASIBLE = "dual_infeasible"
    MAX_ITER_REACHED = "max_iter_reached"
    NOT_RUN = "not_run"
    FAILED = "failed"
    """Any other failure of the back-end (its status in :attr:`QpResult.detail`)."""


class QpResult(NamedTuple):
    """Outcome of one solve.

    Attributes:
        x: the solution (valid only when :attr:`solved`; owned by the workspace, overwritten by its next solve).
        status: the outcome.
        iterations: solver iterations.
        solve_time_s: wall time of the call (data update included) [s].
        detail: the back-end's own status, e.g. ``"PROXQP_PRIMAL_INFEASIBLE"`` or ``"daqp exit flag -2"``.
    """

    x: np.ndarray
    status: QpStatus
    iterations: int
    solve_time_s: float
    detail: str = ""

    @property
    def solved(self) -> bool:
        return self.status is QpStatus.SOLVED

    @property
    def primal_infeasible(self) -> bool:
        return self.status is QpStatus.PRIMAL_INFEASIBLE


class QpWorkspace(Protocol):
    """What the whole-body controller needs from a dense QP solver (dimensions fixed by the first call)."""

    def solve(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
              u: np.ndarray) -> QpResult:
        """Solve the QP with these data, warm-started from the previous result when configured."""

    def solve_cold(self) -> QpResult:
        """Solve the last QP again from a cold start."""


_PROXQP_STATUS = {
    "PROXQP_SOLVED": QpStatus.SOLVED,
    "PROXQP_PRIMAL_INFEASIBLE": QpStatus.PRIMAL_INFEASIBLE,
    "PROXQP_DUAL_INFEASIBLE": QpStatus.DUAL_INFEASIBLE,
    "PROXQP_MAX_ITER_REACHED": QpStatus.MAX_ITER_REACHED,
    "PROXQP_NOT_RUN": QpStatus.NOT_RUN,
}


def _proxqp_result(qp: proxsuite.proxqp.dense.QP, t0: float) -> QpResult:
    res = qp.results
    info = res.info
    name = info.status.name
    return QpResult(res.x, _PROXQP_STATUS.get(name, QpStatus.FAILED), int(info.iter), time.perf_counter() - t0, name)


class ProxQpWorkspace:
    """A ProxQP dense object, created and initialised by the first :meth:`solve`, only updated afterwards; cold
    re-solves start from the equality-constrained guess.

    Args:
        settings: tolerances, iteration limit and warm start.
    """

    def __init__(self, settings: SolverConfig = SolverConfig()) -> None:
        self.settings = settings
        self._default_guess = _WARM_GUESS if settings.warm_start else _COLD_GUESS
        self._qp: proxsuite.proxqp.dense.QP | None = None

    def _create(self, n: int, n_eq: int, n_in: int) -> proxsuite.proxqp.dense.QP:
        qp = proxsuite.proxqp.dense.QP(n, n_eq, n_in)
        s = qp.settings
        s.eps_abs = self.settings.eps_abs
        s.eps_rel = 0.0
        s.eps_primal_inf = self.settings.eps_infeasibility
        s.eps_dual_inf = self.settings.eps_infeasibility
        s.max_iter = self.settings.max_iter
        s.verbose = False
        s.initial_guess = self._default_guess
        return qp

    def solve(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
              u: np.ndarray) -> QpResult:
        t0 = time.perf_counter()
        qp = self._qp
        if qp is None:
            qp = self._qp = self._create(h.shape[0], a.shape[0], c.shape[0])
            qp.init(h, g, a, b, c, l, u)
        else:
            qp.update(h, g, a, b, c, l, u)
        qp.solve()
        return _proxqp_result(qp, t0)

    def solve_cold(self) -> QpResult:
        t0 = time.perf_counter()
        qp = self._qp
        if qp is None:
            raise RuntimeError("solve() must come first")
        qp.settings.initial_guess = _COLD_GUESS
        qp.solve()
        qp.settings.initial_guess = self._default_guess
        return _proxqp_result(qp, t0)


class DaqpWorkspace:
    """DAQP (a dual active-set solver) on the stacked rows [A; C], preallocated by the first :meth:`solve`.

    Each solve hands DAQP the tick's data (DAQP factorises H and the rows itself); with ``warm_start`` it starts
    from the previous solve's dual solution (its active set), a cold re-solve from none. The equalities are
    DAQP's immutable active rows.

    Args:
        settings: ``eps_abs`` is DAQP's primal feasibility tolerance, ``max_iter`` its active-set iteration limit.
    """

    _EQUALITY_SENSE = 5
    """DAQP's constraint sense of an equality: active (1) and immutable (4)."""
    _STATUS = {1: QpStatus.SOLVED, -1: QpStatus.PRIMAL_INFEASIBLE, -3: QpStatus.DUAL_INFEASIBLE,
               -4: QpStatus.MAX_ITER_REACHED}
    """DAQP's exit flags: 1 optimal, -1 infeasible, -3 unbounded, -4 iteration limit (others: a failure)."""

    def __init__(self, settings: SolverConfig = SolverConfig()) -> None:
        import daqp

        self._daqp = daqp
        self.settings = settings
        self._rows: np.ndarray | None = None
        self._upper = self._lower = np.zeros(0)
        self._sense = np.zeros(0, dtype=np.intc)
        self._objective: tuple[np.ndarray, np.ndarray] | None = None
        self._duals: np.ndarray | None = None

    def _stack(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray, u: np.ndarray) -> None:
        n_eq = a.shape[0]
        if self._rows is None:
            m = n_eq + c.shape[0]
            self._rows = np.empty((m, a.shape[1]))
            self._upper, self._lower = np.empty(m), np.empty(m)
            self._sense = np.zeros(m, dtype=np.intc)
            self._sense[:n_eq] = self._EQUALITY_SENSE
        self._rows[:n_eq] = a
        self._rows[n_eq:] = c
        self._upper[:n_eq] = b
        self._lower[:n_eq] = b
        self._upper[n_eq:] = u
        self._lower[n_eq:] = l

    def _run(self, t0: float, duals: np.ndarray | None) -> QpResult:
        assert self._objective is not None and self._rows is not None
        h, g = self._objective
        x, _, flag, info = self._daqp.solve(h, g, self._rows, self._upper, self._lower, self._sense,
                                            dual_start=duals, primal_tol=self.settings.eps_abs,
                                            iter_limit=self.settings.max_iter)
        status = self._STATUS.get(flag, QpStatus.FAILED)
        self._duals = info["lam"] if status is QpStatus.SOLVED else None
        return QpResult(np.asarray(x), status, int(info["iterations"]), time.perf_counter() - t0,
                        f"daqp exit flag {flag}")

    def solve(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
              u: np.ndarray) -> QpResult:
        t0 = time.perf_counter()
        self._stack(a, b, c, l, u)
        self._objective = (h, g)
        return self._run(t0, self._duals if self.settings.warm_start else None)

    def solve_cold(self) -> QpResult:
        if self._objective is None:
            raise RuntimeError("solve() must come first")
        return self._run(time.perf_counter(), None)


def make_workspace(settings: SolverConfig) -> QpWorkspace:
    """The workspace of ``settings.backend``."""
    if settings.backend == "daqp":
        return DaqpWorkspace(settings)
    return ProxQpWorkspace(settings)


class FaultInjectingQp:
    """A workspace that reports every solve as failed (status :attr:`QpStatus.NOT_RUN`, x NaN) while :attr:`failing`
    is set, and forwards to ``inner`` otherwise (fault injection in closed-loop runs and tests).

    Args:
        inner: the workspace used while not failing.
        failing: initial value of :attr:`failing`.
    """

    def __init__(self, inner: QpWorkspace, failing: bool = False) -> None:
        self.inner = inner
        self.failing = failing
        self._nan = np.zeros(0)

    def _failed(self) -> QpResult:
        return QpResult(self._nan, QpStatus.NOT_RUN, 0, 0.0, "fault injected")

    def solve(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
              u: np.ndarray) -> QpResult:
        if self.failing:
            if self._nan.shape != g.shape:
                self._nan = np.full(g.shape, np.nan)
            return self._failed()
        return self.inner.solve(h, g, a, b, c, l, u)

    def solve_cold(self) -> QpResult:
        return self._failed() if self.failing else self.inner.solve_cold()

