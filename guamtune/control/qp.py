"""Quadratic-program solvers behind one interface, as OSQP's: set up once, update in place, solve.

``min 0.5 x' H x + q' x  s.t.  lo <= A x <= hi``.  A solver is set up with the problem's size and the sparsity
pattern of ``A`` (``solver(n, pattern_A, max_iter, eps, warm_start, cumulative_block)``: the first ``n`` rows of
``A`` may be the cumulative sums over blocks of ``cumulative_block`` variables, which a solver may exploit);
``update_matrices(H, A)`` replaces the matrices (the factorisations are redone only then), ``solve(q, lo, hi,
warm)`` the vectors, and returns a ``QPResult``.  A warm start is the previous solve's (DAQP: its active set) or the ``warm`` guess (OSQP).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse as sp

from guamtune.control.mpc_kernels import block_cumsum, least_distance_step, matvec


@dataclass(frozen=True)
class QPResult:
    """A solve: the solution (``None`` when the solver gave none), whether it is one, iterations, status text."""

    x: np.ndarray | None
    solved: bool
    iterations: int
    status: str


class QPSolver(Protocol):
    """A QP solver set up once for a size and sparsity pattern, its matrices and vectors updated in place."""

    def __init__(self, n: int, pattern_A: np.ndarray, max_iter: int, eps: float, warm_start: bool = True,
                 cumulative_block: int = 0): ...

    def update_matrices(self, H: np.ndarray, A: np.ndarray) -> None: ...

    def solve(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, warm: np.ndarray | None) -> QPResult: ...


class OSQPSolver:
    """OSQP, set up once with fixed sparsity patterns and updated in place; warm-started."""

    def __init__(self, n: int, pattern_A: np.ndarray, max_iter: int, eps: float, warm_start: bool = True,
                 cumulative_block: int = 0):
        import osqp

        self.warm = warm_start
        self.n = n
        iu = np.triu_indices(n)
        order = np.lexsort((iu[0], iu[1]))  # CSC: by column, then row
        self.p_rows, self.p_cols = iu[0][order], iu[1][order]
        P = sp.csc_matrix((np.ones(self.p_rows.size), (self.p_rows, self.p_cols)), shape=(n, n))
        rows, cols = np.nonzero(pattern_A)
        A = sp.csc_matrix((np.ones(rows.size), (rows, cols)), shape=pattern_A.shape)
        A.sort_indices()
        self.a_rows = A.indices.copy()
        self.a_cols = np.repeat(np.arange(A.shape[1]), np.diff(A.indptr))
        self.m = pattern_A.shape[0]
        self.prob = osqp.OSQP()
        self.prob.setup(P, np.zeros(n), A, -np.ones(self.m), np.ones(self.m), verbose=False, warm_starting=warm_start,
                        polishing=False, max_iter=max_iter, eps_abs=eps, eps_rel=eps, adaptive_rho=True)

    def update_matrices(self, H: np.ndarray, A: np.ndarray) -> None:
        self.prob.update(Px=H[self.p_rows, self.p_cols], Ax=A[self.a_rows, self.a_cols])

    def solve(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, warm: np.ndarray | None) -> QPResult:
        self.prob.update(q=q, l=lo, u=hi)
        if self.warm and warm is not None:
            self.prob.warm_start(x=warm)
        res = self.prob.solve(raise_error=False)
        return QPResult(res.x, res.info.status_val == 1, int(res.info.iter), str(res.info.status))  # 1: solved


class DAQPSolver:
    """DAQP (dense active set) in a persistent workspace: matrices set when the model changes, vectors every
    step; each solve starts from the previous solve's active set.  The faster alternative to OSQP here.

    DAQP solves the problem as the least-distance problem it reduces every QP to: with ``H = R' R`` (Cholesky),
    ``y = R x``, ``min 0.5 |y|^2 + (R^-T q)' y  s.t.  lo <= A R^-1 y <= hi``.  The reduction is done here, with
    LAPACK's blocked factorisation and BLAS (``update_matrices``: ``R``, ``R^-1``, ``A R^-1``), and DAQP is given
    ``H = I`` (which it recognises: no factorisation of its own, a third of the time of a model refresh).

    From an empty working set (the previous solve's multipliers all zero, or no warm start) a problem whose
    unconstrained optimum ``-H^-1 q`` satisfies every constraint is DAQP's in one iteration, with that answer
    exactly: most of the MPC's steps; it is returned without calling DAQP (``shortcut``; the cumulative rows
    checked as cumulative sums)."""

    def __init__(self, n: int, pattern_A: np.ndarray, max_iter: int, eps: float, warm_start: bool = True,
                 cumulative_block: int = 0):
        import daqp

        self.model = daqp.Model()
        self.n, self.max_iter, self.warm = n, max_iter, warm_start
        self.m = pattern_A.shape[0]
        self._rinv: np.ndarray | None = None
        self._a: np.ndarray | None = None
        self._set_up = False
        self._cold = np.zeros(self.m, dtype=np.int32)  # no constraint active
        self._cumulative = _cumulative_rows(n, cumulative_block)
        self._empty = True  # DAQP's working set (its warm start) is empty
        self.shortcut = True

    def update_matrices(self, H: np.ndarray, A: np.ndarray) -> None:
        from scipy.linalg import blas, lapack

        r, info = lapack.dpotrf(H, lower=0, clean=1)
        if info != 0:
            raise RuntimeError(f"DAQP: the QP's Hessian is not positive definite (LAPACK dpotrf info {info})")
        rinv = self._rinv = np.ascontiguousarray(lapack.dtrtri(r, lower=0)[0])
        a = self._a = np.empty((self.m, self.n))
        k = 0
        if self._cumulative is not None and np.array_equal(A[: self.n], self._cumulative[0]):
            k, b = self.n, self._cumulative[1]  # rows of cumulative sums: sums of R^-1's block rows
            block_cumsum(rinv, b, a[:k])
        a[k:] = blas.dtrmm(1.0, rinv, A[k:], side=1, lower=0)  # A R^-1, R^-1 upper triangular
        self._k, self._rows = k, np.ascontiguousarray(A[k:])  # the rows checked as they are
        self._block = self._cumulative[1] if k else 1
        if self._set_up:
            self.model.update(A=self._a)

    def solve(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, warm: np.ndarray | None) -> QPResult:
        q, lo, hi = np.ascontiguousarray(q), np.ascontiguousarray(lo), np.ascontiguousarray(hi)
        f, x = np.empty(self.n), np.empty(self.n)
        check = self.shortcut and self._set_up and (self._empty or not self.warm)
        if least_distance_step(self._rinv, q, self._rows, self._k, self._block, lo, hi, check, f, x):
            return QPResult(x, True, 1, "solved")
        if not self._set_up:
            flag = self.model.setup(np.eye(self.n), f, self._a, hi, lo, self._cold.copy())[0]
            if flag < 0:
                raise RuntimeError(f"DAQP setup failed with exit flag {flag}")
            self.model.settings = {"iter_limit": self.max_iter}
            self._set_up = True
        else:
            self.model.update(f=f, bupper=hi, blower=lo, sense=None if self.warm else self._cold.copy())
        y, _fval, flag, info = self.model.solve()
        self._empty = not np.any(info["lam"])
        ok = flag == 1
        matvec(self._rinv, np.ascontiguousarray(y, dtype=float), x)
        return QPResult(x, ok, int(info.get("iterations", 0)), "solved" if ok else f"daqp exit flag {flag}")


def _cumulative_rows(n: int, block: int) -> tuple[np.ndarray, int] | None:
    """The (n, n) matrix of cumulative sums over blocks of ``block`` variables (the MPC's input rows:
    ``u(k+j) - u(k-1) = du_0 + .. + du_j``), and ``block``; None without a block."""
    if block <= 0 or n % block:
        return None
    return np.kron(np.tril(np.ones((n // block, n // block))), np.eye(block)), block


#: The solvers by the name a controller file gives (``solver:``).
SOLVERS: dict[str, type[QPSolver]] = {"osqp": OSQPSolver, "daqp": DAQPSolver}
