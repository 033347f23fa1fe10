"""QP sub-problem solvers with one interface: ProxQP (dense), quadprog (Goldfarb-Idnani) and DAQP (dual active set).

Problem: minimise 1/2 x^T H x + g^T x  s.t.  A x = b,  l <= C x <= u  (infinite bounds allowed).
A failed solve is reported in :class:`QpResult` (``success=False``); it never raises and never returns NaN.
"""

from __future__ import annotations

import time
from abc import ABC, abstractmethod
from dataclasses import dataclass

import numpy as np

from .config import QpSettings
from .jit import kernel
from .least_distance import LeastDistanceForm, inverse_upper_factor
from .quadprog_call import QPGEN2_ERRORS, Qpgen2Call, load_qpgen2

__all__ = ["QpProblem", "QpResult", "QpSolver", "ProxQpSolver", "QuadprogSolver", "DaqpSolver", "make_qp_solver",
           "QP_SOLVERS"]


def _all_finite(x: np.ndarray) -> bool:
    """``np.isfinite(x).all()``; counting is cheaper than the logical reduction on a QP-sized vector."""
    return np.count_nonzero(np.isfinite(x)) == x.size


@kernel
def _largest_violation(ax, b, cx, l, u, has_equalities, has_inequalities):  # pragma: no cover - compiled
    """max |A x - b| (NaN-propagating, as numpy's maximum), then the Python maximum of it and max(l - C x), max(C x -
    u): the violation of :meth:`QpProblem.max_violation` from the products A x and C x."""
    viol = 0.0
    if has_equalities:
        viol = abs(ax[0] - b[0])
        for i in range(1, ax.size):
            v = abs(ax[i] - b[i])
            if v > viol or np.isnan(v):
                viol = v
    if has_inequalities:
        below = l[0] - cx[0]
        above = cx[0] - u[0]
        for i in range(1, cx.size):
            v = l[i] - cx[i]
            if v > below or np.isnan(v):
                below = v
            v = cx[i] - u[i]
            if v > above or np.isnan(v):
                above = v
        if below > viol:  # Python's max(viol, below, above): the first of equals, a NaN only where it comes first
            viol = below
        if above > viol:
            viol = above
    return viol


@kernel
def _same_finite_bounds(l, u, pattern):  # pragma: no cover - compiled
    """True when the finite entries of (l, u) are those marked in ``pattern`` (2 n_in,), as ``isfinite``."""
    n_in = l.size
    if pattern.size != 2 * n_in:
        return False
    for i in range(n_in):
        if np.isfinite(l[i]) != pattern[i] or np.isfinite(u[i]) != pattern[n_in + i]:
            return False
    return True


@kernel
def _pack_quadprog(a, b, c, l, u, g, rows, cmat, bvec, neg_g):  # pragma: no cover - compiled
    """quadprog's rows (C^T x >= b, transposed): A x = b first, then the rows of ``rows`` among [C; -C] (the finite
    lower bounds, then the finite upper ones), with their right-hand sides l or -u; and -g."""
    n_eq = a.shape[0]
    n_in = c.shape[0]
    for i in range(n_eq):
        for j in range(a.shape[1]):
            cmat[i, j] = a[i, j]
        bvec[i] = b[i]
    for k in range(rows.size):
        row = rows[k]
        out = n_eq + k
        if row < n_in:
            for j in range(c.shape[1]):
                cmat[out, j] = c[row, j]
            bvec[out] = l[row]
        else:
            for j in range(c.shape[1]):
                cmat[out, j] = -c[row - n_in, j]
            bvec[out] = -u[row - n_in]
    for j in range(g.size):
        neg_g[j] = -g[j]


@dataclass
class QpProblem:
    """Dense QP data (see module docstring). ``hessian_id`` lets a solver skip an unchanged Hessian."""

    H: np.ndarray
    g: np.ndarray
    A: np.ndarray
    b: np.ndarray
    C: np.ndarray
    l: np.ndarray
    u: np.ndarray
    hessian_id: int | None = None

    def max_violation(self, x: np.ndarray) -> float:
        """Largest violation of the equality and inequality rows at x (0 when feasible)."""
        n_eq, n_in = self.A.shape[0], self.C.shape[0]
        ax = self.A @ x if n_eq else x
        cx = self.C @ x if n_in else x
        return float(_largest_violation(ax, self.b, cx, self.l, self.u, n_eq > 0, n_in > 0))


@dataclass
class QpResult:
    """Outcome of one QP solve."""

    x: np.ndarray
    success: bool
    status: str
    iterations: int
    solve_time_s: float


class QpSolver(ABC):
    """Common interface of the QP back-ends."""

    name: str = "qp"

    def __init__(self, settings: QpSettings) -> None:
        self.settings = settings

    @abstractmethod
    def solve(self, problem: QpProblem) -> QpResult:
        """Solve the problem; failures are reported in the result."""

    def _failure(self, n: int, status: str, t0: float, iterations: int = 0) -> QpResult:
        return QpResult(np.zeros(n), False, status, iterations, time.perf_counter() - t0)


class ProxQpSolver(QpSolver):
    """ProxQP dense back-end: the solver object is created and ``init``-ed once, then ``update``-d.

    It is re-created only if the problem dimensions change.
    """

    name = "proxqp"

    def __init__(self, settings: QpSettings) -> None:
        super().__init__(settings)
        from proxsuite import proxqp  # local import: optional dependency for users of quadprog only

        self._proxqp = proxqp
        self._qp = None
        self._dims: tuple[int, int, int] | None = None
        self._hessian_id: int | None = None
        self._duals: tuple[np.ndarray, np.ndarray] | None = None
        self.num_inits = 0

    def _configure(self, qp: object) -> None:
        s = qp.settings  # type: ignore[attr-defined]
        s.eps_abs = self.settings.eps_abs
        s.eps_rel = 0.0
        s.max_iter = self.settings.max_iter
        s.verbose = False
        guess = self._proxqp.InitialGuess
        s.initial_guess = guess.WARM_START if self.settings.proxqp_dual_warm_start else guess.EQUALITY_CONSTRAINED_INITIAL_GUESS
        s.compute_preconditioner = self.settings.compute_preconditioner
        s.eps_primal_inf = self.settings.proxqp_eps_infeasibility
        s.eps_dual_inf = self.settings.proxqp_eps_infeasibility
        if self.settings.proxqp_mu_in is not None:
            s.default_mu_in = self.settings.proxqp_mu_in

    def solve(self, problem: QpProblem) -> QpResult:
        t0 = time.perf_counter()
        n = problem.H.shape[0]
        dims = (n, problem.A.shape[0], problem.C.shape[0])
        a = problem.A if dims[1] else None
        b = problem.b if dims[1] else None
        try:
            if self._qp is None or dims != self._dims:
                self._qp = self._proxqp.dense.QP(*dims)
                self._configure(self._qp)
                self._qp.init(
                    problem.H, problem.g, a, b, problem.C, problem.l, problem.u,
                    compute_preconditioner=self.settings.compute_preconditioner,
                )
                self._dims = dims
                self._duals = None
                self.num_inits += 1
            else:
                same_h = problem.hessian_id is not None and problem.hessian_id == self._hessian_id
                self._qp.update(
                    None if same_h else problem.H, problem.g, a, b, problem.C, problem.l, problem.u,
                    update_preconditioner=False,
                )
            self._hessian_id = problem.hessian_id
            if self.settings.proxqp_dual_warm_start:
                y, z = self._duals if self._duals is not None else (np.zeros(dims[1]), np.zeros(dims[2]))
                self._qp.solve(np.zeros(n), y, z)
            else:
                self._qp.solve()
        except (RuntimeError, ValueError, TypeError) as exc:  # bad data reported by the binding
            self._qp = None
            return self._failure(n, f"proxqp_error: {exc}", t0)
        res = self._qp.results
        status = res.info.status
        x = np.array(res.x, dtype=float)
        ok = status == self._proxqp.QPSolverOutput.PROXQP_SOLVED and _all_finite(x)
        name = str(status).rsplit(".", 1)[-1]
        if not ok:
            self._duals = None
            return self._failure(n, name, t0, int(res.info.iter))
        self._duals = (np.array(res.y, dtype=float), np.array(res.z, dtype=float))
        return QpResult(x, True, name, int(res.info.iter), time.perf_counter() - t0)


class QuadprogSolver(QpSolver):
    """quadprog (Goldfarb-Idnani dual active set). The Cholesky factor of an unchanged Hessian is reused, and so
    are the row selection of the finite bounds and the buffers of quadprog's constraint matrix (C^T x >= b) while
    the pattern of finite bounds and the dimensions do not change. quadprog's routine is called on those buffers
    (:class:`~planner.quadprog_call.Qpgen2Call`, the bits of ``quadprog.solve_qp`` without its per-call copies);
    ``quadprog.solve_qp`` where the installed quadprog does not export it (``direct=False`` forces that path)."""

    name = "quadprog"

    def __init__(self, settings: QpSettings, direct: bool = True) -> None:
        super().__init__(settings)
        import quadprog

        self._quadprog = quadprog
        self._routine = load_qpgen2() if direct else None
        self._hessian_id: int | None = None
        self._r_inv: np.ndarray | None = None
        self._pattern: tuple[int, int] | None = None  # (equality rows, variables) of the buffers
        self._finite = np.zeros(0, dtype=bool)
        self._rows = np.zeros(0, dtype=np.intp)
        self._cmat = np.zeros((0, 0))
        self._bvec = np.zeros(0)
        self._neg_g = np.zeros(0)
        self._call: Qpgen2Call | None = None

    @property
    def calls_the_routine(self) -> bool:
        """True when solves call quadprog's routine on the kept buffers, False when they go through its wrapper."""
        return self._routine is not None

    def _select_rows(self, problem: QpProblem, n_eq: int, n: int) -> None:
        """Rows of [C; C] (lower, upper) with a finite bound, and quadprog's buffers for them; kept while the finite
        bounds, the equalities and the dimension stay."""
        if self._pattern == (n_eq, n) and _same_finite_bounds(problem.l, problem.u, self._finite):
            return
        self._finite = np.isfinite(np.concatenate((problem.l, problem.u)))
        self._rows = np.flatnonzero(self._finite)
        m = n_eq + self._rows.size
        capacity = n_eq + self._finite.size  # every bound finite
        if self._routine is None or not m:
            self._call = None
            self._cmat = np.zeros((m, n))  # C-order (m, n): its transpose is quadprog's (n, m)
            self._bvec, self._neg_g = np.zeros(m), np.zeros(n)
        else:  # the routine reads the call's buffers, made once for every pattern of this size
            if self._call is None or self._call.n != n or self._call.capacity < capacity:
                self._call = Qpgen2Call(self._routine, n, capacity)
            self._cmat, self._bvec, self._neg_g = self._call.constraints[:m], self._call.bounds[:m], self._call.linear
        self._pattern = (n_eq, n)

    def solve(self, problem: QpProblem) -> QpResult:
        t0 = time.perf_counter()
        n = problem.H.shape[0]
        if self._r_inv is None or problem.hessian_id is None or problem.hessian_id != self._hessian_id:
            r_inv = inverse_upper_factor(problem.H)
            if r_inv is None:
                return self._failure(n, "hessian_not_positive_definite", t0)
            self._r_inv = np.asfortranarray(r_inv)  # quadprog copies it into Fortran order
            self._hessian_id = problem.hessian_id
        n_eq = problem.A.shape[0]
        self._select_rows(problem, n_eq, n)
        _pack_quadprog(problem.A, problem.b, problem.C, problem.l, problem.u, problem.g, self._rows, self._cmat,
                       self._bvec, self._neg_g)
        if self._call is not None:
            code, x, iterations = self._call.solve(self._r_inv, self._bvec.size, n_eq)
            if code:
                return self._failure(n, f"infeasible: {QPGEN2_ERRORS.get(code, f'error {code}')}", t0)
        else:
            try:
                out = self._quadprog.solve_qp(self._r_inv, self._neg_g, self._cmat.T, self._bvec, n_eq, factorized=True)
            except ValueError as exc:
                return self._failure(n, f"infeasible: {exc}", t0)
            x, iterations = np.asarray(out[0], dtype=float), int(out[3][0])
        if not _all_finite(x):
            return self._failure(n, "non_finite", t0)
        return QpResult(x, True, "solved", iterations, time.perf_counter() - t0)


class DaqpSolver(QpSolver):
    """DAQP (dual active set) through one ``daqp.Model`` workspace: set up once, then only updated.

    DAQP is handed the QP in least-distance form (:class:`~planner.least_distance.LeastDistanceForm`): rows
    M = [A; C] R^-1, transformed here only where they changed since the previous solve, and H = I, for which DAQP
    transforms no row itself. The equalities are immutable active rows. An update keeps the previous solve's
    active set as the warm start: the SQP's iterations and the 10 Hz updates change it little. After a failed
    solve the next one starts cold. The workspace is set up again when the dimensions change.
    """

    name = "daqp"
    _EQUALITY_SENSE = 5
    """DAQP's constraint sense of an equality: active (1) and immutable (4)."""
    _SOLVED_FLAGS = (1, 2)
    """DAQP's exit flags of a solution: 1 optimal, 2 optimal with soft constraints (none are used here)."""

    def __init__(self, settings: QpSettings) -> None:
        super().__init__(settings)
        import daqp

        self._daqp = daqp
        self._model = None
        self._form: LeastDistanceForm | None = None
        self._cold = True
        self._cold_sense = np.zeros(0, dtype=np.intc)
        """The senses of a cold start (copied at each use: DAQP keeps its active set in the array it is given)."""

    def _allocate(self, dims: tuple[int, int, int]) -> None:
        """The least-distance form of problems of ``dims``; the workspace is set up anew."""
        n, n_eq, n_in = dims
        self._form = LeastDistanceForm(n, n_eq, n_in)
        self._cold_sense = np.zeros(n_eq + n_in, dtype=np.intc)
        self._cold_sense[:n_eq] = self._EQUALITY_SENSE
        self._model = None

    def _load(self, rows: np.ndarray, lower: np.ndarray, upper: np.ndarray) -> int:
        """Hand the least-distance form to the workspace (set up, or updated); DAQP's exit flag of that step."""
        form = self._form
        if self._model is None:
            self._model = self._daqp.Model()
            self._model.settings = {"primal_tol": self.settings.daqp_primal_tol,
                                    "iter_limit": self.settings.daqp_iter_limit}
            self._cold = False
            # no linear term (f = None): DAQP then keeps no v = R^-T f and shifts no bound by M v at an update
            return int(self._model.setup(form.identity, None, rows, upper, lower, self._cold_sense.copy())[0])
        sense = self._cold_sense.copy() if self._cold else None  # None: the previous active set is the warm start
        self._cold = False
        same_rows = form.rows_transformed == 0  # DAQP's scaled copy of the rows holds: only the bounds are new
        return int(self._model.update(A=None if same_rows else rows, bupper=upper, blower=lower, sense=sense))

    def solve(self, problem: QpProblem) -> QpResult:
        t0 = time.perf_counter()
        n = problem.H.shape[0]
        dims = (n, problem.A.shape[0], problem.C.shape[0])
        if self._form is None or dims != self._form.dims:
            self._allocate(dims)
        if not self._form.factor(problem.H, problem.hessian_id):
            return self._failure(n, "hessian_not_positive_definite", t0)
        flag = self._load(*self._form.load(problem.A, problem.b, problem.C, problem.l, problem.u, problem.g))
        if flag < 0:
            self._model, self._cold = None, True
            return self._failure(n, f"daqp setup exit flag {flag}", t0)
        y, _, flag, info = self._model.solve()
        x = self._form.solution(np.asarray(y, dtype=float))
        if flag not in self._SOLVED_FLAGS or not _all_finite(x):
            self._cold = True
            return self._failure(n, f"daqp exit flag {flag}", t0, int(info["iterations"]))
        return QpResult(x, True, "solved", int(info["iterations"]), time.perf_counter() - t0)


QP_SOLVERS: dict[str, type[QpSolver]] = {"proxqp": ProxQpSolver, "quadprog": QuadprogSolver, "daqp": DaqpSolver}


def make_qp_solver(name: str, settings: QpSettings) -> QpSolver:
    """Solver by name ('proxqp', 'quadprog' or 'daqp')."""
    try:
        cls = QP_SOLVERS[name]
    except KeyError:
        raise ValueError(f"unknown QP solver {name!r}; known: {', '.join(QP_SOLVERS)}") from None
    return cls(settings)
