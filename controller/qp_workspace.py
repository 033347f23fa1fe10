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
from controller.jit import kernel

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
              u: np.ndarray, zero: np.ndarray | None = None) -> QpResult:
        """Solve the QP with these data, warm-started from the previous result when configured.

        ``zero`` (boolean, one entry per variable) marks variables that every feasible point holds at zero, such
        as the contact forces of an unloaded foot. A workspace may solve without them and without the rows that
        involve no other variable; the solution it returns is the whole x, the marked entries zero."""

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
              u: np.ndarray, zero: np.ndarray | None = None) -> QpResult:
        """Solve the QP; ``zero`` is not used (ProxQP's dimensions are fixed by its first solve)."""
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
    DAQP's immutable active rows, which DAQP eliminates (a QR factorisation of them, every solve: most of its
    time, docs/speed.md).

    Variables marked ``zero`` (an unloaded foot's forces) are left out, with the rows that involve no other
    variable (that foot's zero contact rows, CoP and friction rows), after checking that each of those rows
    holds at zero. If one does not (a wrong mark, or an infeasible QP, which DAQP then reports), the whole QP is
    solved. The duals are kept in the rows of the whole QP, so a warm start carries over a contact change.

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
        self._reduced: _ReducedQp | None = None
        self._last_reduced: tuple[int, int] | None = None  # (variables, rows) of the last solve if it was reduced

    def _allocate(self, n: int, n_eq: int, m: int) -> None:
        self._rows = np.empty((m, n))
        self._upper, self._lower = np.empty(m), np.empty(m)
        self._sense = np.zeros(m, dtype=np.intc)
        self._sense[:n_eq] = self._EQUALITY_SENSE
        self._reduced = _ReducedQp(n, m)

    def _stack(self, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray, u: np.ndarray) -> None:
        assert self._rows is not None
        n_eq = a.shape[0]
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

    def _run_reduced(self, t0: float, size: tuple[int, int], warm: bool) -> QpResult:
        reduced = self._reduced
        assert reduced is not None
        h, g, rows, upper, lower, sense, duals = reduced.views(*size)
        x, _, flag, info = self._daqp.solve(h, g, rows, upper, lower, sense, dual_start=duals if warm else None,
                                            primal_tol=self.settings.eps_abs, iter_limit=self.settings.max_iter)
        status = self._STATUS.get(flag, QpStatus.FAILED)
        _scatter(np.asarray(x), reduced.free, reduced.x)
        if status is QpStatus.SOLVED:
            full = self._duals if self._duals is not None else np.empty(self._upper.shape[0])
            _scatter(info["lam"], reduced.kept, full)
            self._duals = full
        else:
            self._duals = None
        return QpResult(reduced.x, status, int(info["iterations"]), time.perf_counter() - t0,
                        f"daqp exit flag {flag}")

    def solve(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
              u: np.ndarray, zero: np.ndarray | None = None) -> QpResult:
        t0 = time.perf_counter()
        if self._rows is None:
            self._allocate(h.shape[0], a.shape[0], a.shape[0] + c.shape[0])
        self._objective = (h, g)
        warm = self.settings.warm_start and self._duals is not None
        if zero is not None and self._reduced is not None:
            reduced = self._reduced
            # without a warm start the kernel reads no duals: its own output buffer stands in for them
            n_free, n_rows = _reduce(h, g, a, b, c, l, u, zero, self._duals if warm else reduced.duals, warm,
                                     self._EQUALITY_SENSE, reduced.free, reduced.kept, reduced.h, reduced.g,
                                     reduced.rows, reduced.upper, reduced.lower, reduced.sense, reduced.duals)
            if 0 <= n_free < h.shape[0] and n_rows >= 0:
                self._last_reduced = (n_free, n_rows)
                return self._run_reduced(t0, self._last_reduced, warm)
        self._last_reduced = None
        self._stack(a, b, c, l, u)
        return self._run(t0, self._duals if warm else None)

    @property
    def solved_size(self) -> tuple[int, int]:
        """(variables, rows) of the last QP handed to DAQP: the whole QP's, or the reduced one's."""
        if self._last_reduced is not None:
            return self._last_reduced
        return (0, 0) if self._rows is None else (self._rows.shape[1], self._rows.shape[0])

    def solve_cold(self) -> QpResult:
        if self._objective is None:
            raise RuntimeError("solve() must come first")
        if self._last_reduced is not None:
            return self._run_reduced(time.perf_counter(), self._last_reduced, False)
        return self._run(time.perf_counter(), None)


class _ReducedQp:
    """The buffers of a QP without its variables held at zero: flat, so that the leading part of each is a
    C-contiguous array of the reduced size (views kept per size)."""

    def __init__(self, n: int, m: int) -> None:
        self.free = np.zeros(n, dtype=np.int64)
        self.kept = np.zeros(m, dtype=np.int64)
        self.h, self.g, self.rows = np.zeros(n * n), np.zeros(n), np.zeros(m * n)
        self.upper, self.lower, self.duals = np.zeros(m), np.zeros(m), np.zeros(m)
        self.sense = np.zeros(m, dtype=np.intc)
        self.x = np.zeros(n)
        self._views: dict[tuple[int, int], tuple[np.ndarray, ...]] = {}

    def views(self, n_free: int, n_rows: int) -> tuple[np.ndarray, ...]:
        """(H, g, rows, upper, lower, sense, duals) of a QP with ``n_free`` variables and ``n_rows`` rows."""
        views = self._views.get((n_free, n_rows))
        if views is None:
            views = self._views[(n_free, n_rows)] = (
                self.h[: n_free * n_free].reshape(n_free, n_free), self.g[:n_free],
                self.rows[: n_rows * n_free].reshape(n_rows, n_free), self.upper[:n_rows], self.lower[:n_rows],
                self.sense[:n_rows], self.duals[:n_rows])
        return views


@kernel
def _reduce(h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
            u: np.ndarray, zero: np.ndarray, duals: np.ndarray, warm: bool, equality_sense: int, free: np.ndarray,
            kept: np.ndarray, h_out: np.ndarray, g_out: np.ndarray, rows_out: np.ndarray, upper_out: np.ndarray,
            lower_out: np.ndarray, sense_out: np.ndarray, duals_out: np.ndarray) -> tuple[int, int]:  # pragma: no cover
    """Write the QP without the variables marked ``zero`` and without the rows that involve no other variable,
    flat, into the ``_out`` buffers (the stacked rows [A; C] with bounds [b; l] .. [b; u], DAQP's senses and,
    when ``warm``, the kept rows' duals), ``free`` and ``kept`` the indices of the variables and rows kept.
    Returns (variables, rows) kept; rows -1 if a row left out does not hold at zero (its bounds exclude 0, or
    are NaN); (n, 0), with nothing written, when no variable is marked."""
    n, n_eq = h.shape[0], a.shape[0]
    n_free = 0
    for j in range(n):
        if not zero[j]:
            free[n_free] = j
            n_free += 1
    if n_free == n:
        return n, 0
    for r in range(n_free):
        h_row, offset = h[free[r]], r * n_free
        for s in range(n_free):
            h_out[offset + s] = h_row[free[s]]
        g_out[r] = g[free[r]]
    n_rows = 0
    for i in range(n_eq + c.shape[0]):
        row = a[i] if i < n_eq else c[i - n_eq]
        lower = b[i] if i < n_eq else l[i - n_eq]
        upper = b[i] if i < n_eq else u[i - n_eq]
        involved = False
        for r in range(n_free):
            if row[free[r]] != 0.0:
                involved = True
                break
        if not involved:
            if not (lower <= 0.0 and 0.0 <= upper):
                return n_free, -1
            continue
        kept[n_rows] = i
        offset = n_rows * n_free
        for r in range(n_free):
            rows_out[offset + r] = row[free[r]]
        upper_out[n_rows], lower_out[n_rows] = upper, lower
        sense_out[n_rows] = equality_sense if i < n_eq else 0
        if warm:
            duals_out[n_rows] = duals[i]
        n_rows += 1
    return n_free, n_rows


@kernel
def _scatter(values: np.ndarray, indices: np.ndarray, out: np.ndarray) -> None:  # pragma: no cover - compiled
    """``out[:] = 0; out[indices[:len(values)]] = values``."""
    for i in range(out.shape[0]):
        out[i] = 0.0
    for k in range(values.shape[0]):
        out[indices[k]] = values[k]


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
              u: np.ndarray, zero: np.ndarray | None = None) -> QpResult:
        if self.failing:
            if self._nan.shape != g.shape:
                self._nan = np.full(g.shape, np.nan)
            return self._failed()
        return self.inner.solve(h, g, a, b, c, l, u, zero)

    def solve_cold(self) -> QpResult:
        return self._failed() if self.failing else self.inner.solve_cold()

