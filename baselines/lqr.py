"""Discrete-time LQR per decoupled axis, for the corrected rolling model (SphereRoll-v1).

The paper's computed-torque law linearizes the rolling coordinate and leaves the pendulum as
internal dynamics, which are unstable in the corrected model (``docs/background/model.md``,
"Control: the system is underactuated"): it runs away there. A full-state linear controller
stabilizes both bodies. Each axis (``q1`` rolling angle, ``q2`` pendulum angle relative to the
shell) is linearized about the hanging pendulum at rest (eqs. 31-32 with ``sin(q2 - q1) ~ q2 - q1``,
``cos ~ 1``, the velocity-squared term dropped)::

    M0 dd q + G q = B tau,   M0 = M(c = 1),   G = mp g l [[1, -1], [-1, 1]],   B = (kappa, 1)

discretized with a zero-order hold at the control period (``scipy.signal.cont2discrete``), so the
design accounts for slow sampling (the paper's 0.1 s and 0.15 s), and the infinite-horizon
discrete Riccati equation is solved by ``scipy.linalg.solve_discrete_are``.

Reference tracking: the system is invariant under a common shift of ``q1`` and ``q2``, so the
regulated state is the deviation from a reference state ``(q1_d, q1_d + delta_d, dq1_d, dq1_d)``
with feed-forward torque ``tau_d``. ``delta_d`` and ``tau_d`` are what the linear model needs
to accelerate at the reference's ``dd q1_d`` with the pendulum at a constant angle (from
``M0 (a, a) + G (0, delta) = B tau``): exact for constant acceleration and within
``(omega / omega_pendulum)^2`` (about 0.1 % for the paper's circle) for a slow sinusoid.
"""

from __future__ import annotations

import numpy as np

from .base import AxisModel, BasePolicy, check_real, decode, weight_vector

__all__ = ["LQR", "TUNED_WEIGHTS", "discrete_axis_model", "lqr_gain"]

#: Default state weights on ``(q1 - q1_d, q2 - q2_d, dq1 - dq1_d, dq2 - dq2_d)`` (rad, rad/s).
DEFAULT_STATE_WEIGHTS = (10.0, 0.0, 1.0, 0.1)
#: Default torque weight (1 / (N m)^2).
DEFAULT_TORQUE_WEIGHT = 4.0
#: Tuned weights per controller model, picked from about 40 sets on the paper circle at 0.1 and
#: 0.15 s (the benchmark's ``LQR-tuned``; also the MPC's default on the rolling model).
TUNED_WEIGHTS = {
    "rolling": {"state_weights": (300.0, 0.0, 5.0, 0.1), "torque_weight": 1.0},
    "paper": {"state_weights": (100.0, 0.0, 3.0, 0.1), "torque_weight": 1.0},
}


def zero_order_hold(a_c: np.ndarray, b_c: np.ndarray, control_dt: float):
    """Zero-order-hold discretization ``(A_d, B_d)`` of ``dx/dt = A_c x + B_c u``."""
    import scipy.signal  # the [control] extra; imported here so ``import baselines`` needs none

    n = a_c.shape[0]
    a_d, b_d, *_ = scipy.signal.cont2discrete(
        (a_c, b_c, np.eye(n), np.zeros((n, b_c.shape[1]))), control_dt, method="zoh"
    )
    return a_d, b_d


def discrete_axis_model(axis_model: AxisModel, control_dt: float):
    """Zero-order-hold discretization ``(A_d, B_d)`` of the linearized axis at ``control_dt``."""
    a_c, b_c, _ = axis_model.linearized()
    return zero_order_hold(a_c, b_c, control_dt)


def lqr_gain(a_d, b_d, q, r):
    """Gain ``K`` of ``u = -K x`` minimizing ``sum x' Q x + u' R u`` (discrete Riccati)."""
    import scipy.linalg

    p = scipy.linalg.solve_discrete_are(a_d, b_d, q, r)
    return np.linalg.solve(r + b_d.T @ p @ b_d, b_d.T @ p @ a_d)


class LQR(BasePolicy):
    """Discrete-time LQR per axis with reference feed-forward (both models).

    Parameters
    ----------
    control_dt : float
        Control period (s) the gains are designed for, in (0, inf); use the env's ``control_dt``.
    params : SphereParams or dict or None
        The controller's own model parameters.
    model : {"rolling", "paper"}
        The controller's own model variant (``"rolling"`` for SphereRoll-v1).
    state_weights : sequence of 4 floats
        Diagonal of ``Q`` on ``(q1 - q1_d, q2 - q2_d, dq1 - dq1_d, dq2 - dq2_d)``, each in
        [0, inf). Default ``(10, 0, 1, 0.1)``: position error dominates, the rolling rate is
        damped, the pendulum left free except for a little damping of its rate.
    torque_weight : float
        ``R`` on the motor torque (N m), in (0, inf). Default 4, chosen so that a 0.3 m step in
        each axis does not saturate the torque at a 10 ms period (``R = 1`` does); the step
        responses are in ``docs/reproduce/metrics.md``.
    feedforward : bool
        Feed forward the reference's velocity, acceleration, pendulum angle and torque (default
        True); without, the reference state is ``(q1_d, q1_d, 0, 0)`` and ``tau_d = 0``.

    Attributes
    ----------
    gain : ndarray, shape (4,)
        ``K`` of ``tau = tau_d - K (x - x_d)``.
    closed_loop_poles : ndarray
        Eigenvalues of ``A_d - B_d K`` (inside the unit circle).
    """

    def __init__(
        self,
        control_dt: float,
        params=None,
        model: str = "rolling",
        state_weights=DEFAULT_STATE_WEIGHTS,
        torque_weight: float = DEFAULT_TORQUE_WEIGHT,
        feedforward: bool = True,
    ):
        self.control_dt = check_real(control_dt, "control_dt")
        self.axis_model = AxisModel(params, model)
        self.model = self.axis_model.model
        self.params = self.axis_model.params
        self.state_weights = weight_vector(state_weights, "state_weights", 4)
        self.torque_weight = check_real(torque_weight, "torque_weight")
        self.feedforward = bool(feedforward)
        self.a_d, self.b_d = discrete_axis_model(self.axis_model, self.control_dt)
        q = np.diag(self.state_weights)
        r = np.array([[self.torque_weight]])
        try:
            k = lqr_gain(self.a_d, self.b_d, q, r)
        except (np.linalg.LinAlgError, ValueError) as exc:
            raise ValueError(
                f"state_weights={self.state_weights.tolist()} give no stabilizing LQR at "
                f"control_dt={self.control_dt}: {exc}"
            ) from exc
        self.gain = k[0]
        self.closed_loop_poles = np.linalg.eigvals(self.a_d - self.b_d @ k)
        if not np.all(np.abs(self.closed_loop_poles) < 1.0):  # e.g. all state weights zero
            raise ValueError(
                f"state_weights={self.state_weights.tolist()} do not stabilize the axis "
                "(weight the position error, state_weights[0] > 0)"
            )
        self.angle_per_accel, self.torque_per_accel = self.axis_model.steady_acceleration()

    def _torque(self, obs):
        st = decode(obs, self.axis_model)
        delta = np.arctan2(st.s, st.c)  # pendulum angle from vertical, q2 - q1
        k1, k2, k3, k4 = self.gain
        if self.feedforward:
            ref_rate = st.rate + st.de
            delta_d = self.angle_per_accel * st.dd_ref
            tau_d = self.torque_per_accel * st.dd_ref
        else:
            ref_rate = 0.0
            delta_d = 0.0
            tau_d = 0.0
        # x - x_d with q2 = q1 + delta, q2_d = q1_d + delta_d, dq2 = dq1 + d(delta)/dt
        dq1 = -st.e
        dq2 = dq1 + (delta - delta_d)
        dw1 = st.rate - ref_rate
        dw2 = dw1 + st.pend_rate
        return tau_d - (k1 * dq1 + k2 * dq2 + k3 * dw1 + k4 * dw2)

    def __repr__(self) -> str:
        return (
            f"LQR(control_dt={self.control_dt}, model={self.model!r}, "
            f"state_weights={self.state_weights.tolist()}, torque_weight={self.torque_weight})"
        )
