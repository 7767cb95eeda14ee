"""Quadratic-program solvers behind one interface, as OSQP's: set up once, update in place, solve.

``min 0.5 x' H x + q' x  s.t.  lo <= A x <= hi``.  A solver is set up with the problem's size and the sparsity
pattern of ``A`` (``solver(n, pattern_A, max_iter, eps, warm_start)``); ``update_matrices(H, A)`` replaces the
matrices (the factorisations are redone only then), ``solve(q, lo, hi, warm)`` the vectors, and returns a
``QPResult``.  A warm start is the previous solve's (DAQP: its active set) or the ``warm`` guess (OSQP).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Protocol

import numpy as np
import scipy.sparse as sp


@dataclass(frozen=True)
class QPResult:
    """A solve: the solution (``None`` when the solver gave none), whether it is one, iterations, status text."""

    x: np.ndarray | None
    solved: bool
    iterations: int
    status: str


class QPSolver(Protocol):
    """A QP solver set up once for a size and sparsity pattern, its matrices and vectors updated in place."""

    def __init__(self, n: int, pattern_A: np.ndarray, max_iter: int, eps: float, warm_start: bool = True): ...

    def update_matrices(self, H: np.ndarray, A: np.ndarray) -> None: ...

    def solve(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, warm: np.ndarray | None) -> QPResult: ...


class OSQPSolver:
    """OSQP, set up once with fixed sparsity patterns and updated in place; warm-started."""

    def __init__(self, n: int, pattern_A: np.ndarray, max_iter: int, eps: float, warm_start: bool = True):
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
    step; each solve starts from the previous solve's active set.  The faster alternative to OSQP here."""

    def __init__(self, n: int, pattern_A: np.ndarray, max_iter: int, eps: float, warm_start: bool = True):
        import daqp

        self.model = daqp.Model()
        self.n, self.max_iter, self.warm = n, max_iter, warm_start
        self.m = pattern_A.shape[0]
        self._matrices: tuple[np.ndarray, np.ndarray] | None = None
        self._set_up = False
        self._cold = np.zeros(self.m, dtype=np.int32)  # no constraint active

    def update_matrices(self, H: np.ndarray, A: np.ndarray) -> None:
        self._matrices = (np.ascontiguousarray(H), np.ascontiguousarray(A))
        if self._set_up:
            self.model.update(H=self._matrices[0], A=self._matrices[1])

    def solve(self, q: np.ndarray, lo: np.ndarray, hi: np.ndarray, warm: np.ndarray | None) -> QPResult:
        q, lo, hi = np.ascontiguousarray(q), np.ascontiguousarray(lo), np.ascontiguousarray(hi)
        if not self._set_up:
            H, A = self._matrices
            flag = self.model.setup(H, q, A, hi, lo, self._cold.copy())[0]
            if flag < 0:
                raise RuntimeError(f"DAQP setup failed with exit flag {flag}")
            self.model.settings = {"iter_limit": self.max_iter}
            self._set_up = True
        else:
            self.model.update(f=q, bupper=hi, blower=lo, sense=None if self.warm else self._cold.copy())
        x, _fval, flag, info = self.model.solve()
        ok = flag == 1
        return QPResult(np.asarray(x), ok, int(info.get("iterations", 0)), "solved" if ok else f"daqp exit flag {flag}")


#: The solvers by the name a controller file gives (``solver:``).
SOLVERS: dict[str, type[QPSolver]] = {"osqp": OSQPSolver, "daqp": DAQPSolver}
