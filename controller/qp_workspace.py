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
              u: np.ndarray, zero: np.ndarray | None = None, deferred: int = 0) -> QpResult:
        """Solve the QP with these data, warm-started from the previous result when configured.

        ``zero`` (boolean, one entry per variable) marks variables that every feasible point holds at zero, such
        as the contact forces of an unloaded foot. A workspace may solve without them and without the rows that
        involve no other variable; the solution it returns is the whole x, the marked entries zero.

        ``deferred``: the number of C's last rows expected to hold at the solution without being active, such
        as joint-torque limits. A workspace may solve without them first and keep that solution when it
        satisfies them (it is then the whole QP's optimum); otherwise it solves the whole QP."""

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
              u: np.ndarray, zero: np.ndarray | None = None, deferred: int = 0) -> QpResult:
        """Solve the QP; ``zero`` and ``deferred`` are not used (ProxQP's dimensions are fixed by its first
        solve)."""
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
    solved. The ``deferred`` last rows of C (the joint-torque limits) are left out of a first solve; its solution
    is kept if it satisfies them, since it is then the whole QP's optimum, and the QP is solved with them
    otherwise (or if that first solve fails). The duals are kept in the rows of the whole QP, so a warm start
    carries over a contact change and a deferred row's activation.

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
        self._data: tuple | None = None  # the arguments of the last solve()
        # the duals of the last solved QP, in the whole QP's rows, and the buffer the next solve writes
        self._duals, self._candidate = np.zeros(0), np.zeros(0)
        self._has_duals = False
        self._row_indices = np.zeros(0, dtype=np.int64)
        self._reduced: _ReducedQp | None = None
        self._leading: dict[int, tuple[np.ndarray, ...]] = {}  # rows -> views of the stacked QP's leading rows
        self._stacked = False  # the last solve()'s rows are in the stacked buffers
        self._last_size: tuple[int, int] = (0, 0)  # (variables, rows) of the last QP handed to DAQP

    def _allocate(self, n: int, n_eq: int, m: int) -> None:
        self._rows = np.empty((m, n))
        self._upper, self._lower = np.empty(m), np.empty(m)
        self._sense = np.zeros(m, dtype=np.intc)
        self._sense[:n_eq] = self._EQUALITY_SENSE
        self._duals, self._candidate = np.zeros(m), np.zeros(m)
        self._row_indices = np.arange(m)  # the stacked QP's rows, for its duals' scatter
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

    def _leading_rows(self, rows: int) -> tuple[np.ndarray, ...]:
        """(rows, upper, lower, sense) of the stacked QP's first ``rows`` rows (views, kept per size)."""
        views = self._leading.get(rows)
        if views is None:
            assert self._rows is not None
            views = self._leading[rows] = (self._rows[:rows], self._upper[:rows], self._lower[:rows],
                                           self._sense[:rows])
        return views

    def _run(self, t0: float, rows: int, warm: bool) -> QpResult:
        """DAQP on the stacked QP's first ``rows`` rows; the duals go to :attr:`_candidate` (zeros after them)."""
        h, g, a, b, c, l, u = self._data[:7]
        if not self._stacked:
            self._stack(a, b, c, l, u)
            self._stacked = True
        stacked, upper, lower, sense = self._leading_rows(rows)
        x, _, flag, info = self._daqp.solve(h, g, stacked, upper, lower, sense,
                                            dual_start=self._duals[:rows] if warm else None,
                                            primal_tol=self.settings.eps_abs, iter_limit=self.settings.max_iter)
        status = self._STATUS.get(flag, QpStatus.FAILED)
        if status is QpStatus.SOLVED:
            _scatter(info["lam"], self._row_indices, self._candidate)  # zeros after its ``rows`` rows
        self._last_size = (h.shape[0], rows)
        return QpResult(np.asarray(x), status, int(info["iterations"]), time.perf_counter() - t0,
                        f"daqp exit flag {flag}")

    def _run_reduced(self, t0: float, size: tuple[int, int], warm: bool) -> QpResult:
        """DAQP on the reduced QP that :func:`_reduce` wrote; the duals go to :attr:`_candidate`, in the whole
        QP's rows."""
        reduced = self._reduced
        assert reduced is not None
        h, g, rows, upper, lower, sense, duals = reduced.views(*size)
        x, _, flag, info = self._daqp.solve(h, g, rows, upper, lower, sense, dual_start=duals if warm else None,
                                            primal_tol=self.settings.eps_abs, iter_limit=self.settings.max_iter)
        status = self._STATUS.get(flag, QpStatus.FAILED)
        _scatter(np.asarray(x), reduced.free, reduced.x)
        if status is QpStatus.SOLVED:
            _scatter(info["lam"], reduced.kept, self._candidate)
        self._last_size = size
        return QpResult(reduced.x, status, int(info["iterations"]), time.perf_counter() - t0,
                        f"daqp exit flag {flag}")

    def _solve_rows(self, t0: float, inequalities: int, warm: bool) -> QpResult:
        """The last QP with only the first ``inequalities`` rows of C; without its ``zero`` variables when they
        can be left out."""
        h, g, a, b, c, l, u, zero, _ = self._data
        reduced = self._reduced
        if zero is not None and reduced is not None:
            # without a warm start the kernel reads no duals: its own output buffer stands in for them
            n_free, n_rows = _reduce(h, g, a, b, c, l, u, inequalities, zero, self._duals if warm else reduced.duals,
                                     warm, self._EQUALITY_SENSE, reduced.free, reduced.kept, reduced.h, reduced.g,
                                     reduced.rows, reduced.upper, reduced.lower, reduced.sense, reduced.duals)
            if 0 <= n_free < h.shape[0] and n_rows >= 0:
                return self._run_reduced(t0, (n_free, n_rows), warm)
        return self._run(t0, a.shape[0] + inequalities, warm)

    def _solve(self, t0: float, warm: bool) -> QpResult:
        """The last QP, its deferred rows first left out; the duals kept for the next warm start (none if the
        solve failed)."""
        _, _, _, _, c, l, u, _, deferred = self._data
        self._stacked = False
        n_c = c.shape[0]
        if deferred == 0:
            result = self._solve_rows(t0, n_c, warm)
        else:
            kept = n_c - deferred
            first = self._solve_rows(t0, kept, warm)
            if first.solved and _rows_hold(c, l, u, first.x, kept):
                result = first
            else:  # a deferred row is violated (or the first solve failed): the whole QP, from the same start
                result = self._solve_rows(t0, n_c, warm)
                result = result._replace(iterations=result.iterations + first.iterations)
        self._has_duals = result.solved
        if result.solved:
            self._duals, self._candidate = self._candidate, self._duals
        return result

    def solve(self, h: np.ndarray, g: np.ndarray, a: np.ndarray, b: np.ndarray, c: np.ndarray, l: np.ndarray,
              u: np.ndarray, zero: np.ndarray | None = None, deferred: int = 0) -> QpResult:
        t0 = time.perf_counter()
        if self._rows is None:
            self._allocate(h.shape[0], a.shape[0], a.shape[0] + c.shape[0])
        if not 0 <= deferred <= c.shape[0]:
            raise ValueError(f"deferred must be within 0..{c.shape[0]} (the rows of C), got {deferred}")
        self._data = (h, g, a, b, c, l, u, zero, deferred)
        return self._solve(t0, self.settings.warm_start and self._has_duals)

    @property
    def solved_size(self) -> tuple[int, int]:
        """(variables, rows) of the last QP handed to DAQP: the whole QP's, or the reduced one's."""
        return self._last_size

    def solve_cold(self) -> QpResult:
        if self._data is None:
            raise RuntimeError("solve() must come first")
        return self._solve(time.perf_counter(), False)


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
            u: np.ndarray, n_c: int, zero: np.ndarray, duals: np.ndarray, warm: bool, equality_sense: int,
            free: np.ndarray, kept: np.ndarray, h_out: np.ndarray, g_out: np.ndarray, rows_out: np.ndarray,
            upper_out: np.ndarray, lower_out: np.ndarray, sense_out: np.ndarray,
            duals_out: np.ndarray) -> tuple[int, int]:  # pragma: no cover - compiled
    """Write the QP with only the first ``n_c`` rows of C, without the variables marked ``zero`` and without the
    rows that involve no other variable, flat, into the ``_out`` buffers (the stacked rows [A; C] with bounds
    [b; l] .. [b; u], DAQP's senses and, when ``warm``, the kept rows' duals), ``free`` and ``kept`` the indices
    of the variables and rows kept.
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
    for i in range(n_eq + n_c):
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
def _rows_hold(c: np.ndarray, l: np.ndarray, u: np.ndarray, x: np.ndarray, first: int) -> bool:  # pragma: no cover
    """Whether ``l <= C x <= u`` holds in each row from ``first`` on (False for a NaN)."""
    for i in range(first, c.shape[0]):
        value = 0.0
        row = c[i]
        for j in range(x.shape[0]):
            value += row[j] * x[j]
        if not (l[i] <= value <= u[i]):
            return False
    return True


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
              u: np.ndarray, zero: np.ndarray | None = None, deferred: int = 0) -> QpResult:
        if self.failing:
            if self._nan.shape != g.shape:
                self._nan = np.full(g.shape, np.nan)
            return self._failed()
        return self.inner.solve(h, g, a, b, c, l, u, zero, deferred)

    def solve_cold(self) -> QpResult:
        return self._failed() if self.failing else self.inner.solve_cold()

