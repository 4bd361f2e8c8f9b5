"""Linear MPC with the motors' voltage limits as constraints, a QP solved by OSQP at every sample.

Source: the condensed linear MPC of Maciejowski, Predictive Control with Constraints (2002), ch. 2-3,
on the LQI's design model (control/linear.py: the believed model linearised at the reference's set-point,
the angles' integrators, Bryson's weights Q, R) with the terminal weight P of the discrete Riccati
equation (dlqr's S): with no constraint active its first move is the LQR's, u = u0 - K xi (Scokaert &
Rawlings 1998; tests/test_standard_controllers.py holds it to that). Over N samples, xi[k+1] = Aa xi[k] +
Ba du[k]:

    min  sum_{k<N} xi[k]' Q xi[k] + du[k]' R du[k] + xi[N]' P xi[N]
    s.t. -limit - u0 <= du[k] <= limit - u0                        (each motor, each sample)

condensed to min 1/2 U' H U + f(xi0)' U over U = (du[0], ..., du[N-1]), solved by OSQP (Stellato et al.,
Math. Prog. Comp. 2020; warm-started from the last solution), and u = u0 + du[0].
Commands voltages (rotor actuation); the deviation, the prediction of the unmeasured states and the
integrators are the LQI's own functions (control/lqi.py), the move is the QP's. Runs serially (a QP solver
per sample is no lane: said in one line when a campaign asks).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np

from ..config import setting
from . import lqi
from .interface import Controller
from .linear import LinearDesign, LinearOptions


@dataclass(frozen=True)
class MPCOptions(LinearOptions):
    horizon: int = setting(20, "samples", "the prediction horizon N", ge=1, le=500)


class MPC(Controller):
    """The constrained linear MPC of the module docstring: the LQI with the QP's first move for -K xi."""

    Options = MPCOptions
    commands = "voltage"
    signals = (("E_yaw", "rad*s"), ("E_pitch", "rad*s"), ("qp_iterations", "1"))
    tuning = lqi.LQI.tuning  # the same weights (the horizon is the option's)

    def __init__(self, options, context):
        import osqp
        from scipy import sparse

        super().__init__(options, context)
        self.design = g = LinearDesign(options, context)  # the design model, its LQR
        self.c = lqi.constants_of(g)
        N, m = options.horizon, 2
        nx = g.Aa.shape[0]
        # xi[k] = Phi[k] xi0 + Gamma[k] U (k = 1..N): the condensed predictions
        Phi, Gamma = np.zeros((N, nx, nx)), np.zeros((N, nx, N * m))
        A_pow = np.eye(nx)
        for k in range(N):
            A_pow = g.Aa @ A_pow
            Phi[k] = A_pow
            for j in range(k + 1):
                Gamma[k][:, j * m : (j + 1) * m] = np.linalg.matrix_power(g.Aa, k - j) @ g.Ba
        Qbar = [g.Q] * (N - 1) + [g.S]  # the weights of xi[1..N]: Q, then the terminal P
        H = np.kron(np.eye(N), g.R) + sum(Gamma[k].T @ Qbar[k] @ Gamma[k] for k in range(N))
        self.F = sum(Gamma[k].T @ Qbar[k] @ Phi[k] for k in range(N))  # f = F xi0 (xi0' Q xi0: a constant)
        H = 0.5 * (H + H.T)
        low = np.tile(-g.limits - g.u0, N)
        high = np.tile(g.limits - g.u0, N)
        self.solver = osqp.OSQP()
        self.solver.setup(sparse.csc_matrix(np.triu(H)), np.zeros(N * m), sparse.identity(N * m, format="csc"), low,
                          high, eps_abs=1e-9, eps_rel=1e-9, max_iter=20000, polishing=False, verbose=False)  # fmt: skip
        self.reset()

    def reset(self) -> None:
        self.x = lqi.LQI.initial(self.c)
        self.iterations = 0.0  # (the solver keeps its last solution: the next warm start)

    def move(self, xi: np.ndarray) -> np.ndarray:
        """du[0] of the QP at augmented state xi (its other moves kept as the next warm start)."""
        self.solver.update(q=self.F @ xi)
        result = self.solver.solve(raise_error=False)  # (its status is checked here, in one line)
        if result.info.status_val not in (1, 2):  # solved, or solved to a looser accuracy
            raise ArithmeticError(f"the MPC's QP failed: {result.info.status}")
        self.iterations = float(result.info.iter)
        return result.x[:2]

    def output(self, t, y, r, d):
        g, c, x = self.design, self.c, self.x
        measured, internal = lqi.deviation(c, x, y, r)
        xi = np.zeros(g.Aa.shape[0])  # the augmented deviation in the design's order
        xi[g.measured] = measured
        xi[g.internal] = internal[: len(g.internal)]
        xi[-2:] = x[3], x[4]
        du = self.move(xi)
        u_tail, u_main, self.x = lqi.move_to(c, x, y, r, measured, internal, c[lqi.U0] + du[0], c[lqi.U0 + 1] + du[1])
        return u_tail, u_main

    def update(self, saturated_tail, saturated_main):
        self.x = lqi.LQI.update(self.c, self.x, saturated_tail, saturated_main)

    def traces(self):
        return (*lqi.LQI.traces(self.c, self.x), self.iterations)
