"""The condensed quadratic program of the MPC (the paper's cost, in the input increments ``du`` over the control
horizon): its Hessian, linear term and attitude-constraint rows for one prediction model ``x+ = Ad x + Bd u + d``.
"""

from __future__ import annotations

from typing import TYPE_CHECKING

import numpy as np

if TYPE_CHECKING:
    from guamtune.control.mpc import MPCConfig

N_X, N_U = 8, 13
THETA, PHI = 3, 7  # pitch and bank in the LPV state [u, w, q, theta, v, p, r, phi]


class CondensedQP:
    """The condensed MPC quadratic program of one prediction model, in the decision variables ``du``."""

    def __init__(self, cfg: MPCConfig):
        self.cfg = cfg
        hp, hc = cfg.hp, cfg.hc
        sy = np.asarray(cfg.output_scale)
        self.qy0 = np.asarray(cfg.output_weights) / sy**2
        self.qy = np.tile(self.qy0, hp)  # (hp*8,)
        self.counts = np.array([[hp - max(j, l) for l in range(hc)] for j in range(hc)], dtype=float)
        self._input_terms((0.0, 0.0))
        self.lower_tri = np.kron(np.tril(np.ones((hc, hc))), np.eye(N_U))  # cumulative sums of du
        self.step = np.array([[i + 1 - j for j in range(hc)] for i in range(hp)])  # block (i, j) uses Psi_{i+1-j}
        self.attitude_index = np.r_[np.arange(hp) * N_X + THETA, np.arange(hp) * N_X + PHI]

    def _input_terms(self, shares: tuple[float, float]) -> None:
        """The input magnitude and rate terms at these regime shares (``guamtune.control.regime_weights``)."""
        hp, hc = self.cfg.hp, self.cfg.hc
        su = np.asarray(self.cfg.input_scale)
        qu = self.cfg.input_weights(shares) / su**2
        qdu = self.cfg.rate_weights(shares) / su**2
        # input magnitude over the horizon: u(i) = u_prev + sum_{j <= min(i, hc-1)} du_j
        self.h_u = np.kron(self.counts, np.diag(qu)) + np.kron(np.eye(hc), np.diag(qdu))
        # linear term of the input magnitude: block j of T^T Qu (1 x du_prev) is (hp - j) Qu du_prev
        self.tq = np.kron(np.array([hp - j for j in range(hc)], dtype=float)[:, None], np.diag(qu))  # (hc*13, 13)

    def set_regime(self, output_factors: np.ndarray, shares: tuple[float, float]) -> None:
        """For the models made from now on: output weights ``output_factors`` times the configured ones, input
        weights at the regime ``shares`` (rebuilt only when some input weight depends on the regime)."""
        self.qy = np.tile(self.qy0 * output_factors, self.cfg.hp)
        if self.cfg.regime_dependent_inputs:
            self._input_terms(shares)

    def model(self, Ad: np.ndarray, Bd: np.ndarray) -> dict[str, np.ndarray]:
        """Prediction matrices of ``x(i+1) = Ad x(i) + Bd u(i) + d``, i = 0..hp-1."""
        hp, hc = self.cfg.hp, self.cfg.hc
        powers = np.empty((hp + 1, N_X, N_X))
        powers[0] = np.eye(N_X)
        for i in range(1, hp + 1):
            powers[i] = Ad @ powers[i - 1]
        psi = np.zeros((hp + 1, N_X, N_U))  # psi[n] = sum_{t<n} A^t B
        lam = np.zeros((hp + 1, N_X, N_X))
        for n in range(1, hp + 1):
            psi[n] = psi[n - 1] + powers[n - 1] @ Bd
            lam[n] = lam[n - 1] + powers[n - 1]
        blocks = psi[np.clip(self.step, 0, None)] * (self.step >= 1)[:, :, None, None]
        M = blocks.transpose(0, 2, 1, 3).reshape(hp * N_X, hc * N_U)
        H = M.T @ (self.qy[:, None] * M) + self.h_u
        return {"Phi": powers[1:].reshape(hp * N_X, N_X), "Psi": psi[1:].reshape(hp * N_X, N_U),
                "Lam": lam[1:].reshape(hp * N_X, N_X), "M": M, "H": 0.5 * (H + H.T)}

    @staticmethod
    def free_response(m: dict[str, np.ndarray], dx0: np.ndarray, du_prev: np.ndarray, d: np.ndarray) -> np.ndarray:
        """Predicted state deviations ``x(1..hp)`` with the inputs held at ``du_prev`` (stacked)."""
        return m["Phi"] @ dx0 + m["Psi"] @ du_prev + m["Lam"] @ d

    def attitude_rows(self, m: dict[str, np.ndarray]) -> np.ndarray:
        """(2 hp, hc 13) rows of ``M`` predicting theta (first hp) and phi (next hp) over the horizon."""
        hp = self.cfg.hp
        return m["M"].reshape(hp, N_X, -1)[:, [THETA, PHI], :].transpose(1, 0, 2).reshape(2 * hp, -1)

    def attitudes(self, stacked: np.ndarray) -> np.ndarray:
        """theta (first hp) then phi (next hp) of stacked predicted states, in the order of ``attitude_rows``."""
        return stacked[self.attitude_index]

    def linear_term(self, m: dict[str, np.ndarray], output_error: np.ndarray, du_prev: np.ndarray) -> np.ndarray:
        """``q`` of ``0.5 du' H du + q' du``: ``output_error`` is the free response minus the reference (stacked)."""
        return m["M"].T @ (self.qy * output_error) + self.tq @ du_prev
