"""Linear model predictive control per decoupled axis, the torque bound as a hard constraint.

Each axis uses the LQR's model (:mod:`baselines.lqr`): the decoupled equations (eqs. 31-32)
linearized about the hanging pendulum and discretized with a zero-order hold at the control
period, ``x_{k+1} = A_d x_k + B_d tau_k`` with ``x = (q1, q2, dq1, dq2)``.

Reference over the horizon. Only the current reference position, velocity and acceleration are
observed, so the reference is extrapolated at constant acceleration ``a`` (as the LQR's
feed-forward assumes). That reference, with the pendulum at the constant angle ``delta_d`` and
the constant torque ``tau_d`` that sustain the acceleration, is an exact trajectory of the
linear model. In the deviations ``z = x - x_ref`` and ``v = tau - tau_d`` the problem is
therefore the same at every step::

    minimize    sum_{k=1..N-1} z_k' Q z_k + sum_{k=0..N-1} v_k' R v_k + z_N' P z_N
    subject to  z_{k+1} = A_d z_k + B_d v_k,   -tau_max - tau_d <= v_k <= tau_max - tau_d

with ``P`` the LQR's cost-to-go (the discrete Riccati solution), so that where the bound is not
active the first move is exactly the LQR's. The states are eliminated (condensed QP in the
``N`` torques per axis); only the linear term (from ``z_0``) and the bounds change between
steps. All axes of a batch are one block-diagonal QP, solved by OSQP, warm-started from the
previous solution shifted by one step.
"""

from __future__ import annotations

import math

import numpy as np

from .base import AxisModel, BasePolicy, check_real, decode, weight_vector
from .lqr import TUNED_WEIGHTS, discrete_axis_model, lqr_gain

__all__ = ["MPC", "DEFAULT_HORIZON_TIME"]

#: Default state weights on ``(q1 - q1_d, q2 - q2_d, dq1 - dq1_d, dq2 - dq2_d)`` per model,
#: with a torque weight of 1. Rolling model: those of the benchmark's tuned LQR, which saturate
#: the torque at the start from rest; heavier ones gain < 1 % on the paper circle. Printed
#: model: the LQR's defaults; heavier ones track its circle better but diverge on 0.3-0.5 m
#: steps at 0.15 s (as the tuned LQR does there).
DEFAULT_STATE_WEIGHTS = {
    "rolling": TUNED_WEIGHTS["rolling"]["state_weights"],
    "paper": (10.0, 0.0, 1.0, 0.1),
}
DEFAULT_TORQUE_WEIGHT = 1.0
#: Default prediction horizon (s), at most :data:`MAX_DEFAULT_STEPS` control steps.
DEFAULT_HORIZON_TIME = 1.5
MAX_DEFAULT_STEPS = 60


def condensed_qp(a_d, b_d, q, r, p, horizon: int):
    """``(H, F)`` of the condensed QP: cost ``1/2 v' H v + (F z0)' v`` (+ const) over ``N`` moves.

    ``Z = Phi z0 + Gamma v`` stacks ``z_1 .. z_N``; ``H = 2 (Gamma' Qbar Gamma + Rbar)`` and
    ``F = 2 Gamma' Qbar Phi`` with ``Qbar = diag(Q, .., Q, P)``.
    """
    n = a_d.shape[0]
    powers = [np.eye(n)]
    for _ in range(horizon):
        powers.append(a_d @ powers[-1])
    phi = np.vstack(powers[1:])
    gamma = np.zeros((horizon * n, horizon))
    for k in range(horizon):  # z_{k+1} depends on v_0 .. v_k
        for j in range(k + 1):
            gamma[k * n : (k + 1) * n, j] = (powers[k - j] @ b_d)[:, 0]
    qbar = np.kron(np.eye(horizon), q)
    qbar[-n:, -n:] = p
    h = 2.0 * (gamma.T @ qbar @ gamma + r * np.eye(horizon))
    f = 2.0 * gamma.T @ qbar @ phi
    return 0.5 * (h + h.T), f


class MPC(BasePolicy):
    """Receding-horizon tracking per axis with the torque bound as a hard constraint.

    Parameters
    ----------
    control_dt : float
        Control period (s) the model is discretized at, in (0, inf); the env's ``control_dt``.
    horizon : int or None
        Prediction horizon in control steps, an integer >= 1. Default: 1.5 s worth of steps, at
        most 60 (at 1 ms periods the terminal LQR cost covers the rest).
    params : SphereParams or dict or None
        The controller's own model parameters.
    model : {"rolling", "paper"}
        The controller's own model variant (``"rolling"`` for SphereRoll-v1).
    state_weights : sequence of 4 floats or None
        Diagonal of ``Q`` on ``(q1 - q1_d, q2 - q2_d, dq1 - dq1_d, dq2 - dq2_d)`` (rad, rad/s),
        each in [0, inf). Default (None): ``(300, 0, 5, 0.1)`` for the rolling model,
        ``(100, 0, 3, 0.1)`` for the printed one.
    torque_weight : float
        ``R`` on the torque deviation from the feed-forward (1 / (N m)^2), in (0, inf).
        Default 1.
    tolerance : float
        OSQP's absolute and relative tolerance, in (0, 0.01). Default 1e-6.

    Attributes
    ----------
    lqr_gain : ndarray, shape (4,)
        The unconstrained controller's gain (the first move where no bound is active).
    solver_failures : int
        Solves OSQP did not finish; those steps fall back to the clipped LQR torque.
    """

    def __init__(
        self,
        control_dt: float,
        horizon: int | None = None,
        params=None,
        model: str = "rolling",
        state_weights=None,
        torque_weight: float = DEFAULT_TORQUE_WEIGHT,
        tolerance: float = 1e-6,
    ):
        self.control_dt = check_real(control_dt, "control_dt")
        if horizon is None:
            horizon = min(MAX_DEFAULT_STEPS, max(1, math.ceil(DEFAULT_HORIZON_TIME / control_dt)))
        if isinstance(horizon, bool) or not isinstance(horizon, (int, np.integer)) or horizon < 1:
            raise ValueError(f"horizon must be an integer >= 1 (control steps), got {horizon!r}")
        self.horizon = int(horizon)
        self.tolerance = check_real(tolerance, "tolerance", high=1e-2)
        self.axis_model = AxisModel(params, model)
        self.model = self.axis_model.model
        self.params = self.axis_model.params
        if state_weights is None:
            state_weights = DEFAULT_STATE_WEIGHTS[self.model]
        self.state_weights = weight_vector(state_weights, "state_weights", 4)
        self.torque_weight = check_real(torque_weight, "torque_weight")
        self.a_d, self.b_d = discrete_axis_model(self.axis_model, self.control_dt)
        q = np.diag(self.state_weights)
        r = np.array([[self.torque_weight]])
        try:
            import scipy.linalg

            p = scipy.linalg.solve_discrete_are(self.a_d, self.b_d, q, r)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ValueError(
                f"state_weights={self.state_weights.tolist()} give no stabilizing terminal "
                f"cost at control_dt={self.control_dt}: {exc}"
            ) from exc
        self.lqr_gain = lqr_gain(self.a_d, self.b_d, q, r)[0]
        self.hessian, self.linear = condensed_qp(self.a_d, self.b_d, q, r, p, self.horizon)
        # The steady pendulum angle and torque per unit reference acceleration (as the LQR).
        self.angle_per_accel, self.torque_per_accel = self.axis_model.steady_acceleration()
        self.solver_failures = 0
        self._solvers: dict[int, tuple] = {}

    def _solver(self, blocks: int):
        """The OSQP problem of ``blocks`` axes (cached per batch size) and its last solution."""
        if blocks not in self._solvers:
            import osqp
            import scipy.sparse as sp

            h = sp.block_diag([sp.csc_matrix(np.triu(self.hessian))] * blocks, format="csc")
            n = blocks * self.horizon
            solver = osqp.OSQP()
            limit = np.full(n, self.axis_model.max_torque)
            solver.setup(
                h,
                np.zeros(n),
                sp.identity(n, format="csc"),
                -limit,
                limit,
                eps_abs=self.tolerance,
                eps_rel=self.tolerance,
                max_iter=20000,
                polishing=False,
                verbose=False,
            )
            self._solvers[blocks] = (solver, None)
        return self._solvers[blocks]

    def deviations(self, obs):
        """``(z0, tau_d)``: the state's deviation from the reference, shape ``(N, 2, 4)``, and
        the feed-forward torque, shape ``(N, 2)``, per axis."""
        st = decode(obs, self.axis_model)
        delta = np.arctan2(st.s, st.c)  # pendulum angle from vertical, q2 - q1
        delta_d = self.angle_per_accel * st.dd_ref
        tau_d = self.torque_per_accel * st.dd_ref
        dq1 = -st.e
        dw1 = -st.de
        z0 = np.stack([dq1, dq1 + (delta - delta_d), dw1, dw1 + st.pend_rate], axis=-1)
        return z0, tau_d

    def _torque(self, obs):
        z0, tau_d = self.deviations(obs)
        blocks = z0.shape[0] * 2
        solver, last = self._solver(blocks)
        z0 = z0.reshape(blocks, 4)
        tau_d = tau_d.reshape(blocks)
        limit = self.axis_model.max_torque
        lin = (z0 @ self.linear.T).reshape(-1)
        low = np.repeat(-limit - tau_d, self.horizon)
        high = np.repeat(limit - tau_d, self.horizon)
        fallback = np.clip(tau_d - z0 @ self.lqr_gain, -limit, limit)
        if not np.all(np.isfinite(lin)) or not np.all(np.isfinite(tau_d)):
            self.solver_failures += 1
            return np.nan_to_num(fallback).reshape(-1, 2)
        solver.update(q=lin, l=low, u=high)
        if last is not None:  # shift the previous plan by one step
            shifted = np.concatenate([last[:, 1:], last[:, -1:]], axis=1).reshape(-1)
            solver.warm_start(x=np.clip(shifted, low, high))
        result = solver.solve(raise_error=False)
        if result.info.status_val not in (1, 2) or not np.all(np.isfinite(result.x)):
            self.solver_failures += 1
            self._solvers[blocks] = (solver, None)
            return fallback.reshape(-1, 2)
        plan = result.x.reshape(blocks, self.horizon)
        self._solvers[blocks] = (solver, plan)
        return (tau_d + plan[:, 0]).reshape(-1, 2)

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_solvers"] = {}  # OSQP objects do not pickle; rebuilt on first use
        return state

    def __repr__(self) -> str:
        return (
            f"MPC(control_dt={self.control_dt}, horizon={self.horizon}, model={self.model!r}, "
            f"state_weights={self.state_weights.tolist()}, torque_weight={self.torque_weight})"
        )
