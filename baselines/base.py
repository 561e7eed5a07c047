"""Shared pieces of the classical baselines: argument checks, the controller's own model and the
decoding of SphereRoll observations into per-axis rolling-angle quantities.

Axis convention (paper, eqs. 29-32): axis 0 is ``(theta, alpha)``, driven by ``tau_x`` (action 0),
which moves the robot along the ground's y; axis 1 is ``(phi, beta)``, driven by ``tau_y``
(action 1), which moves it along x. A controller converts ground-frame errors into rolling angles
with *its own* model's mapping ``ground = sign * R * angle`` (``y = -R theta, x = R phi`` for the
printed model, ``y = R theta, x = -R phi`` for the rolling model), so a controller whose model
differs from the plant's sees the plant through the wrong lens -- exactly what a model-mismatch
benchmark asks for.
"""

from __future__ import annotations

import numpy as np

from sphere_env import dynamics as _dyn
from sphere_env.checks import real_in as check_real
from sphere_env.params import SphereParams, as_params
from sphere_env.sphere_roll import Obs

__all__ = ["AxisModel", "AxisState", "decode", "BasePolicy", "check_real", "weight_vector"]

OBS_DIM = Obs.DIM

# Observation columns gathered per axis: pairs (axis 0, axis 1) of each quantity.
_GATHER = np.concatenate(
    [
        [1, 0],  # position error (ground y for axis 0, x for axis 1)
        [3, 2],  # velocity error
        [5, 4],  # reference acceleration
        [7, 6],  # sphere velocity
        [Obs.SIN_ALPHA_REL, Obs.SIN_BETA_REL],  # sin of the pendulum angle from vertical
        [Obs.COS_ALPHA_REL, Obs.COS_BETA_REL],  # cos of it
        [Obs.RATE_ALPHA_REL, Obs.RATE_BETA_REL],  # its rate / RATE_SCALE
    ]
)  # flat: columns 2k, 2k + 1 of the gathered array are quantity k for axes 0, 1


class AxisModel:
    """The decoupled model of one rolling axis (eqs. 31-32) as the controller believes it.

    Both axes share it. With ``A = (Ms + mp) R^2 + Is``, ``d = mp l^2 + Ip``, ``b = mp R l``,
    ``c = cos(q2 - q1)``, ``s = sin(q2 - q1)``, ``sigma = +1`` (printed model) or ``-1``
    (rolling model) and ``kappa = 1`` or ``0``::

        M = [[A + d + 2 sigma b c, -(d + sigma b c)], [-(d + sigma b c), d]]
        V = [sigma b s (dq1 - dq2)^2 - mp g l s,  mp g l s],   Q = [kappa tau, tau]

    Parameters
    ----------
    params : SphereParams or dict or None
        The controller's parameters (default: the paper's).
    model : {"paper", "rolling"}
    """

    def __init__(self, params: SphereParams | dict | None = None, model: str = "paper"):
        self.model = _dyn.check_model(model)
        self.params = as_params(params)
        k = _dyn.model_constants(self.params, self.model)
        self.A, self.d, self.b, self.mgl = k[_dyn.K_A], k[_dyn.K_D], k[_dyn.K_B], k[_dyn.K_MGL]
        self.sigma, self.kappa, self.radius = k[_dyn.K_SIGMA], k[_dyn.K_KAPPA], k[_dyn.K_R]
        #: ground = ground_sign * R * angle, for (axis 0, axis 1) = (theta -> y, phi -> x)
        self.ground_sign = np.array([k[_dyn.K_GY], k[_dyn.K_GX]])
        self.max_torque = self.params.max_torque
        self._ad = self.A * self.d
        self._b2 = self.b * self.b
        self._sb = self.sigma * self.b
        self._na0 = (1.0 + self.kappa) * self.d
        # Per-quantity, per-axis scale turning gathered observation rows into axis units.
        to_angle = 1.0 / (self.ground_sign * self.radius)
        self._scale = np.concatenate(
            [
                to_angle,
                to_angle,
                to_angle,
                to_angle,
                np.ones(2),
                np.ones(2),
                np.full(2, Obs.RATE_SCALE),
            ]
        )

    def linearizing_terms(self, s, c, pend_rate):
        """``(n_a, det, n_h)`` with ``dd q1 = (n_a tau - n_h) / det`` (partial linearization).

        From ``dd q = M^-1 (B tau - V)``, ``B = (kappa, 1)``, with the closed-form 2x2 inverse::

            det = A d - b^2 c^2 > 0
            n_a = (1 + kappa) d + sigma b c              (a = n_a / det = [M^-1 B]_1)
            n_h = sigma b s (d (dq1 - dq2)^2 + mp g l c)  (h = n_h / det = [M^-1 V]_1)

        Printed model: ``a = (2 d + b c) / det M``; rolling model: ``a = (d - b c) / det M``
        (docs/background/model.md, "Control: the system is underactuated").
        ``pend_rate = d(q2 - q1)/dt`` (only its square enters).
        """
        det = self._ad - self._b2 * (c * c)
        n_a = self._na0 + self._sb * c
        n_h = self._sb * s * (self.d * (pend_rate * pend_rate) + self.mgl * c)
        return n_a, det, n_h

    def input_gain_and_bias(self, s, c, pend_rate):
        """``(a, h)`` with ``dd q1 = a tau - h``: ``a = [M^-1 B]_1``, ``h = [M^-1 V]_1``."""
        n_a, det, n_h = self.linearizing_terms(s, c, pend_rate)
        return n_a / det, n_h / det

    def hanging_input_gain(self) -> float:
        """``a`` with the pendulum hanging straight down (``c = 1``)."""
        return float(self.input_gain_and_bias(0.0, 1.0, 0.0)[0])

    def hanging_gain_numerator(self) -> float:
        """``n_a`` with the pendulum hanging straight down (``c = 1``)."""
        return float(self.linearizing_terms(0.0, 1.0, 0.0)[0])

    def steady_acceleration(self) -> tuple[float, float]:
        """``(angle, torque)`` per unit rolling acceleration ``a`` of the linear model with the
        pendulum at a constant angle ``delta``: ``M0 (a, a) + G (0, delta) = B tau``, i.e.
        ``[[-mgl, -kappa], [mgl, -1]] (delta, tau) = -M0 (1, 1)`` for ``a = 1``."""
        _, _, m0 = self.linearized()
        lhs = np.array([[-self.mgl, -self.kappa], [self.mgl, -1.0]])
        angle, torque = np.linalg.solve(lhs, -m0.sum(axis=1))
        return float(angle), float(torque)

    def linearized(self):
        """Continuous-time linearization about the hanging pendulum at rest.

        Returns ``(A_c, B_c)`` for the state ``(q1, q2, dq1, dq2)``: ``M0 dd q + G q = B tau``
        with ``M0 = M(c = 1)`` and ``G = mp g l [[1, -1], [-1, 1]]`` (from ``V``, eq. 32).
        """
        m0 = np.array(
            [
                [self.A + self.d + 2 * self.sigma * self.b, -(self.d + self.sigma * self.b)],
                [-(self.d + self.sigma * self.b), self.d],
            ]
        )
        g = self.mgl * np.array([[1.0, -1.0], [-1.0, 1.0]])
        m0_inv = np.linalg.inv(m0)
        a_c = np.zeros((4, 4))
        a_c[:2, 2:] = np.eye(2)
        a_c[2:, :2] = -m0_inv @ g
        b_c = np.zeros((4, 1))
        b_c[2:, 0] = m0_inv @ np.array([self.kappa, 1.0])
        return a_c, b_c, m0


class AxisState:
    """Per-axis quantities decoded from a batch of observations, each of shape ``(N, 2)``.

    Attributes
    ----------
    e : rolling-angle error ``q1_d - q1`` (rad)
    de : its rate ``dq1_d - dq1`` (rad/s)
    dd_ref : reference rolling acceleration ``dd q1_d`` (rad/s^2)
    rate : rolling rate ``dq1`` (rad/s)
    s, c : sine and cosine of the pendulum's angle from vertical, ``q2 - q1``
    pend_rate : ``d(q2 - q1)/dt`` (rad/s), the pendulum's rate relative to vertical
    """

    __slots__ = ("e", "de", "dd_ref", "rate", "s", "c", "pend_rate")

    def __init__(self, cols):
        self.e, self.de, self.dd_ref = cols[:, 0:2], cols[:, 2:4], cols[:, 4:6]
        self.rate, self.s, self.c = cols[:, 6:8], cols[:, 8:10], cols[:, 10:12]
        self.pend_rate = cols[:, 12:14]


def decode(obs: np.ndarray, model: AxisModel) -> AxisState:
    """Decode a batch ``(N, 14)`` of observations into rolling-angle quantities per axis."""
    return AxisState(obs[:, _GATHER].astype(np.float64) * model._scale)


def weight_vector(values, name: str, size: int) -> np.ndarray:
    """``values`` as ``size`` weights in [0, inf) (a scalar is repeated), else ``ValueError``."""
    try:
        arr = np.asarray(values, dtype=np.float64)
    except (TypeError, ValueError):
        raise ValueError(
            f"{name} must be {size} real numbers in [0, inf), got {values!r}"
        ) from None
    if arr.shape == ():
        arr = np.full(size, float(arr))
    if arr.shape != (size,) or not np.all(np.isfinite(arr)) or np.any(arr < 0):
        raise ValueError(f"{name} must be {size} real numbers in [0, inf), got {values!r}")
    return arr


class BasePolicy:
    """Stable-Baselines3-style ``predict`` around a batched torque law in N m.

    A memoryless policy implements ``_torque(obs) -> (N, 2)``. A policy with state sets
    :attr:`state_size` and implements ``_torque_with_state(obs, state) -> (torque, state)``;
    :meth:`predict` then keeps SB3's recurrent protocol (the state passed back in, zeroed where
    ``episode_start`` is true). Shapes, batching and the torque bound are handled here for both.
    """

    axis_model: AxisModel
    #: Columns of the per-observation state a policy with memory carries (0: memoryless).
    state_size: int = 0

    def _torque(self, obs: np.ndarray) -> np.ndarray:  # pragma: no cover - abstract
        raise NotImplementedError

    def _torque_with_state(self, obs: np.ndarray, state: np.ndarray):  # pragma: no cover
        raise NotImplementedError

    def torque(self, obs: np.ndarray) -> np.ndarray:
        """The unclipped motor torques ``(N, 2)`` in N m of a memoryless policy for a batch."""
        return self._torque(np.asarray(obs))

    def _start_state(self, state, episode_start, n: int) -> np.ndarray:
        state = np.zeros((n, self.state_size)) if state is None else np.array(state, dtype=float)
        if state.shape != (n, self.state_size):
            raise ValueError(
                f"state must have shape ({n}, {self.state_size}) or be None, got {state.shape}"
            )
        if episode_start is not None:
            state[np.broadcast_to(np.asarray(episode_start, dtype=bool), (n,))] = 0.0
        return state

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        """Normalized motor torques for one observation ``(14,)`` or a batch ``(N, 14)``.

        Parameters
        ----------
        observation : array_like, shape (14,) or (N, 14)
            SphereRoll observations (see ``SphereRollEnv``'s observation table).
        state : ndarray of shape (N, state_size) or None
            A policy with state: what the previous call returned (None starts an episode).
            Ignored by memoryless policies.
        episode_start : array_like of bool, shape (N,), optional
            A policy with state zeroes the state of the observations where it is true.
        deterministic : bool
            Ignored: the policies are deterministic; accepted for SB3 compatibility.

        Returns
        -------
        action : ndarray of float32, shape (2,) or (N, 2)
            ``(tau_x, tau_y) / max_torque`` clipped to [-1, 1] (the paper's 2.5 N m saturation).
        state : ndarray of shape (N, state_size), or None for a memoryless policy
        """
        obs = np.asarray(observation)
        single = obs.ndim == 1
        if single:
            obs = obs[None, :]
        if obs.ndim != 2 or obs.shape[1] != OBS_DIM:
            raise ValueError(
                f"observation must have shape ({OBS_DIM},) or (N, {OBS_DIM}), got "
                f"{np.shape(observation)}"
            )
        if self.state_size:
            state = self._start_state(state, episode_start, obs.shape[0])
            tau, state = self._torque_with_state(obs, state)
        else:
            tau, state = self._torque(obs), None
        # np.minimum/np.maximum: several times faster than np.clip on one observation
        action = np.minimum(np.maximum(tau * (1.0 / self.axis_model.max_torque), -1.0), 1.0)
        action = action.astype(np.float32)
        return (action[0] if single else action), state

    def __call__(self, observation):
        """``predict(observation)[0]``."""
        return self.predict(observation)[0]
