"""quadprog's Goldfarb-Idnani routine (``qpgen2_``) called on buffers kept between solves, without its wrapper.

``quadprog.solve_qp`` copies its four inputs, allocates five work arrays and acquires a buffer for each of the
nine on every call: about 40 us of a 100 us NMPC QP. :class:`Qpgen2Call` owns those buffers for one problem size
and calls the same C routine through ctypes, with the inputs the wrapper would hand it (the buffers reset as the
wrapper allocates them), so a solve gives the bits of ``quadprog.solve_qp``. Where the installed quadprog does not
export the routine, :func:`load_qpgen2` gives None and the caller uses ``quadprog.solve_qp``.
"""

from __future__ import annotations

import ctypes

import numpy as np

from .jit import kernel

__all__ = ["Qpgen2Call", "load_qpgen2", "QPGEN2_ERRORS"]

QPGEN2_ERRORS = {1: "constraints are inconsistent, no solution", 2: "matrix G is not positive definite"}
"""``qpgen2_``'s error codes, with the messages of ``quadprog.solve_qp``'s ValueError."""


def load_qpgen2() -> ctypes._CFuncPtr | None:
    """The ctypes function of the installed quadprog's ``qpgen2_``, or None when its module does not export it."""
    import quadprog

    try:
        routine = ctypes.CDLL(quadprog.__file__).qpgen2_
    except (OSError, AttributeError):
        return None
    pointer, integer = ctypes.c_void_p, ctypes.c_int
    # (G, a, n, sol, lagr, crval, C, b, q, meq, iact, nact, iters, work, factorized), as quadprog.pyx declares it
    routine.argtypes = [pointer, pointer, integer, pointer, pointer, pointer, pointer, pointer, integer, integer,
                        pointer, pointer, pointer, pointer, integer]
    routine.restype = integer
    return routine


@kernel
def _reset(r_inv_t, factor_t, sol, lagr, crval, iact, nact, iters, work):  # pragma: no cover - compiled
    """The routine's inputs and work arrays as the wrapper makes them: a copy of R^-1 (the routine overwrites it;
    both given transposed, C-ordered: the memory of the Fortran-ordered matrix), zeros elsewhere."""
    source, target = r_inv_t.reshape(-1), factor_t.reshape(-1)
    for i in range(target.size):
        target[i] = source[i]
    for buffer in (sol, lagr, crval, work):
        for i in range(buffer.size):
            buffer[i] = 0.0
    for buffer in (iact, nact, iters):
        for i in range(buffer.size):
            buffer[i] = 0


class Qpgen2Call:
    """The buffers of quadprog's routine for ``n`` variables and up to ``capacity`` constraint rows, and the call.

    Before each :meth:`solve` of a QP with m rows (1 <= m <= capacity) the caller writes the first m rows of
    :attr:`constraints` ((capacity, n), C-order: row i is column i of quadprog's (n, m) matrix in Fortran order), the
    first m entries of :attr:`bounds` and :attr:`linear` (n,) (the ``a`` of quadprog's 1/2 x^T G x - a^T x); the
    routine may overwrite them. The buffers (and the pointers handed to the routine) are made once: numpy's
    ``ctypes`` addresses cost more than a solve.
    """

    def __init__(self, routine: ctypes._CFuncPtr, n: int, capacity: int) -> None:
        self._routine = routine
        self.n, self.capacity = n, capacity
        self.constraints = np.zeros((capacity, n))
        self.bounds = np.zeros(capacity)
        self.linear = np.zeros(n)
        self._factor_t = np.zeros((n, n))  # the Fortran-ordered factor's memory, as its C-ordered transpose
        self._sol = np.zeros(n)
        self._lagr = np.zeros(capacity)
        self._crval = np.zeros(1)
        self._iact = np.zeros(capacity, dtype=np.int32)
        self._nact = np.zeros(1, dtype=np.int32)
        self._iters = np.zeros(2, dtype=np.int32)
        self._work = np.zeros(self._work_size(capacity))
        address = ctypes.c_void_p
        self._pointers = tuple(address(a.ctypes.data) for a in (
            self._factor_t, self.linear, self._sol, self._lagr, self._crval, self.constraints, self.bounds, self._iact,
            self._nact, self._iters, self._work))

    def _work_size(self, m: int) -> int:
        """The length of the work array the wrapper allocates for m rows."""
        r = min(self.n, m)
        return 2 * self.n + 2 * m + r * (r + 5) // 2

    def solve(self, r_inv: np.ndarray, rows: int, equalities: int) -> tuple[int, np.ndarray, int]:
        """(error code (0: solved, else a key of :data:`QPGEN2_ERRORS`), solution (a new array), iterations) of the
        QP of the first ``rows`` rows, the first ``equalities`` of them equalities, with the factor R^-1 (n, n) of
        its Hessian in Fortran order."""
        if not 1 <= rows <= self.capacity:
            raise ValueError(f"quadprog's routine takes 1 to {self.capacity} rows here, got {rows}")
        m = rows
        _reset(r_inv.T, self._factor_t, self._sol, self._lagr[:m], self._crval, self._iact[:m], self._nact,
               self._iters, self._work[: self._work_size(m)])
        g, a, sol, lagr, crval, c, b, iact, nact, iters, work = self._pointers
        code = self._routine(g, a, self.n, sol, lagr, crval, c, b, m, equalities, iact, nact, iters, work, 1)
        return int(code), self._sol.copy(), int(self._iters[0])
