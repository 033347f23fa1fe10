"""The dense QP solver behind the whole-body controller: one ProxQP object, initialised once, then updated.

    minimise 1/2 x^T H x + g^T x   subject to  A x = b,  l <= C x <= u

The controller talks to a :class:`QpWorkspace` (two calls: solve the tick's QP, solve it again from a cold
start) and decides the retry itself
(``WholeBodyController._solve``); tests and fault injection pass another workspace to the
controller's constructor.
"""

from __future__ import annotations

import time
from typing import NamedTuple, Protocol

import numpy as np
import proxsuite

from controller.config import SolverConfig

QpStatus = proxsuite.proxqp.QPSolverOutput
"""ProxQP's solver status (``QpStatus.PROXQP_SOLVED``, ``QpStatus.PROXQP_PRIMAL_INFEASIBLE``, ...)."""
_WARM_GUESS = proxsuite.proxqp.InitialGuess.WARM_START_WITH_PREVIOUS_RESULT
_COLD_GUESS = proxsuite.proxqp.InitialGuess.EQUALITY_CONSTRAINED_INITIAL_GUESS


class QpResult(NamedTuple):
    """Outcome of one solve.

    Attributes:
        x: the solution (valid only when :attr:`solved`; owned by the workspace, overwritten by its next solve).
        status: solver status.
        iterations: solver iterations.
        solve_time_s: wall time of the call (data update included) [s].
    """

    x: np.ndarray
    status: QpStatus
    iterations: int
    solve_time_s: float

    @property
    def solved(self) -> bool:
        return self.status == QpStatus.PROXQP_SOLVED

    @property
    def primal_infeasible(self) -> bool:
        return self.status == QpStatus.PROXQP_PRIMAL_INFEASIBLE


class QpWorkspace(Protocol):
    """What the whole-body controller needs from a dense QP solver (dimensions fixed by the first call)."""

    def solve(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
              u: np.ndarray) -> QpResult:
        """Solve the QP with these data, warm-started from the previous result when configured."""

    def solve_cold(self) -> QpResult:
        """Solve the last QP again from a cold (equality-constrained) initial guess."""



class ProxQpWorkspace:
    """A ProxQP dense object, created and initialised by the first :meth:`solve`, only updated afterwards.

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
        res = qp.results
        info = res.info
        return QpResult(res.x, info.status, int(info.iter), time.perf_counter() - t0)

    def solve_cold(self) -> QpResult:
        t0 = time.perf_counter()
        qp = self._qp
        if qp is None:
            raise RuntimeError("solve() must come first")
        qp.settings.initial_guess = _COLD_GUESS
        qp.solve()
        qp.settings.initial_guess = self._default_guess
        res = qp.results
        info = res.info
        return QpResult(res.x, info.status, int(info.iter), time.perf_counter() - t0)


class FaultInjectingQp:
    """A workspace that reports every solve as failed (status ``PROXQP_NOT_RUN``, x NaN) while :attr:`failing`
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
        return QpResult(self._nan, QpStatus.PROXQP_NOT_RUN, 0, 0.0)

    def solve(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
              u: np.ndarray) -> QpResult:
        if self.failing:
            if self._nan.shape != g.shape:
                self._nan = np.full(g.shape, np.nan)
            return self._failed()
        return self.inner.solve(h, g, a, b, c, l, u)

    def solve_cold(self) -> QpResult:
        return self._failed() if self.failing else self.inner.solve_cold()

