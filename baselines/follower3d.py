"""A path follower for the full 3D robot (SphereRoll3D-v1): it turns by tilting its axle.

The decoupled models never yaw. The 3D robot turns like a car whose steering angle is the
axle's tilt: rolling sideways by ``s`` tilts the axle by ``phi = -s / R`` (the lean motor's
decoupled axis, ``x = -R phi``), and rolling forward at ``v`` on a tilted axle turns the
heading at ``v tan(phi) / R`` (measured in MuJoCo: ``tests/test_follower3d.py``), a car with
wheelbase ``R``. A circle of curvature ``k`` is driven at the tilt ``phi = atan(k R)``, with the
pendulum leaning as eq. (39) says.

The tilt is not in the observation; the follower integrates it from the sideways velocity
(observation entry 6 in the heading frame), so it is a policy with state, used as
Stable-Baselines3's recurrent policies are: ``action, state = predict(obs, state,
episode_start)``; ``state=None`` starts an episode.

Three laws, chosen per robot and step:

- moving reference, robot near the path (``capture`` m) and the path within ``align`` of its
  rolling direction: the heading-frame LQR of SphereRoll-v1 unchanged, which tracks the paper's
  circle as on the decoupled model;
- a moving reference otherwise: pure pursuit of a point ``lookahead`` m ahead on the
  reference's tangent line, its curvature ``kappa`` turned into a tilt ``atan(kappa R)``
  (at most ``max_tilt``) that the lean motor's LQR axis holds; the drive axis tracks the
  reference's speed and its along-track error;
- a fixed target (steps): the same pursuit of the target itself; when the target lies inside
  the smallest turning circle (radius ``R / tan(max_tilt)``), the robot first rolls straight
  away from it until it can turn onto it; within ``capture`` m, the LQR.
"""

from __future__ import annotations

import numpy as np

from ._common import BasePolicy, check_real
from .lqr import LQR

__all__ = ["PathFollower3D"]

# Below this reference speed (m/s) the reference counts as a fixed target.
_MOVING = 0.02


class PathFollower3D(BasePolicy):
    """Path follower for SphereRoll3D-v1: pure pursuit with the axle's tilt as steering.

    Parameters
    ----------
    control_dt : float
        The env's control period (s), in (0, inf).
    params : SphereParams or dict or None
        The robot (default: the paper's).
    max_tilt : float
        Largest commanded axle tilt (rad), in (0, 1.2].
    lookahead : float
        Pure pursuit's lookahead on a moving reference's tangent (m), in (0, inf).
    capture : float
        Distance to the reference (m) within which the LQR takes over, in (0, inf).

    Notes
    -----
    ``predict(observation, state=None, episode_start=None)`` returns ``(action, state)``;
    pass ``state`` back at the next step, with ``episode_start`` True where an episode has
    just begun (SB3's ``evaluate_policy`` does both). ``state`` has shape ``(n, 3)``: the tilt
    estimate (rad), the last sideways velocity (m/s) and the "rolling away" flag.
    """

    stateful = True

    def __init__(
        self,
        control_dt: float,
        params=None,
        max_tilt: float = np.radians(40.0),
        lookahead: float = 0.2,
        capture: float = 0.15,
    ):
        self.control_dt = check_real(control_dt, "control_dt")
        self.lqr = LQR(self.control_dt, params)
        self.axis_model = self.lqr.axis_model
        self.params = self.lqr.params
        self.radius = self.params.radius
        self.max_tilt = check_real(max_tilt, "max_tilt", high=1.2)
        self.lookahead = check_real(lookahead, "lookahead")
        self.capture = check_real(capture, "capture")
        self.min_turn_radius = self.radius / np.tan(self.max_tilt)
        # along-track error cap (m) on a moving reference, for a fixed target, and the
        # pseudo-error that rolls the robot away from a target inside its turning circle
        self.path_error_cap, self.target_error_cap, self.away_error = 0.4, 0.1, 0.1
        # rolling away ends when the pursuit circle is this much wider than the tightest turn
        self.enter_away, self.leave_away = 1.1, 1.6
        self.align = np.radians(45.0)
        self.align_error = 0.1  # m: the LQR on a moving reference only this close to it

    def predict(self, observation, state=None, episode_start=None, deterministic: bool = True):
        obs = np.asarray(observation)
        single = obs.ndim == 1
        batch = obs[None, :] if single else obs
        n = batch.shape[0]
        state = np.zeros((n, 3)) if state is None else np.array(state, dtype=np.float64)
        if state.shape != (n, 3):
            raise ValueError(f"state must have shape ({n}, 3) or be None, got {state.shape}")
        if episode_start is not None:
            state[np.broadcast_to(np.asarray(episode_start, dtype=bool), (n,))] = 0.0
        modified, new_state = self._virtual_observation(batch.astype(np.float64), state)
        action, _ = super().predict(modified)
        return (action[0] if single else action), new_state

    def _torque(self, obs):
        return self.lqr._torque(obs)

    def _virtual_observation(self, o: np.ndarray, state: np.ndarray):
        """The observation the inner LQR acts on, and the next state."""
        radius, dt = self.radius, self.control_dt
        vx, vy = o[:, 6], o[:, 7]
        # tilt = -(sideways displacement) / R, trapezoid rule over the last step
        tilt = state[:, 0] - dt * (state[:, 1] + vx) / (2.0 * radius)
        ex, ey = o[:, 0], o[:, 1]
        vrx, vry = vx + o[:, 2], vy + o[:, 3]
        speed_ref = np.hypot(vrx, vry)
        moving = speed_ref > _MOVING
        ux, uy = vrx / np.maximum(speed_ref, 1e-9), vry / np.maximum(speed_ref, 1e-9)

        # fixed target: pursue it; roll away first when it is inside the turning circle
        dist2 = ex * ex + ey * ey
        pursuit_radius = dist2 / np.maximum(2.0 * np.abs(ex), 1e-9)
        was_away = state[:, 2] > 0.5
        limit = np.where(was_away, self.leave_away, self.enter_away) * self.min_turn_radius
        away = (pursuit_radius < limit) & (np.sqrt(dist2) > self.capture) & ~moving
        toward = np.where(ey + vy >= 0.0, 1.0, -1.0)  # keep rolling the way it rolls
        angle = np.arctan2(np.abs(ex), np.abs(ey))
        arc = np.sqrt(dist2) * np.where(angle > 1e-6, angle / np.maximum(np.sin(angle), 1e-6), 1)
        kappa = np.where(away, 0.0, 2.0 * ex / np.maximum(dist2, 0.05**2))
        forward = np.where(away, -np.where(ey >= 0.0, 1.0, -1.0) * self.away_error, toward * arc)
        forward = np.clip(forward, -self.target_error_cap, self.target_error_cap)
        vel_err = o[:, 3]
        accel = o[:, 5]

        # moving reference: pursue a point ahead on its tangent line, track its speed
        along = ex * ux + ey * uy
        cx = ex - along * ux + self.lookahead * ux
        cy = ey - along * uy + self.lookahead * uy
        direction = np.where(uy >= 0.0, 1.0, -1.0)
        kappa = np.where(moving, 2.0 * cx / np.maximum(cx * cx + cy * cy, 1e-6), kappa)
        forward = np.where(
            moving,
            direction * np.clip(along, -self.path_error_cap, self.path_error_cap),
            forward,
        )
        vel_err = np.where(moving, direction * speed_ref - vy, vel_err)
        accel = np.where(moving, 0.0, accel)

        target_tilt = np.clip(-np.arctan(kappa * radius), -self.max_tilt, self.max_tilt)
        aligned = moving & (np.abs(vrx) <= np.abs(vry) * np.tan(self.align))
        near = np.where(
            moving, aligned & (np.sqrt(dist2) < self.align_error), np.sqrt(dist2) < self.capture
        )
        out = o.copy()
        keep = near  # the LQR on the observation as it is
        out[:, 1] = np.where(keep, ey, forward)
        out[:, 3] = np.where(keep, o[:, 3], vel_err)
        out[:, 5] = np.where(keep, o[:, 5], accel)
        # lean axis: hold the target tilt (a lateral "position" R * tilt), no sideways drift
        out[:, 0] = np.where(keep, ex, radius * (tilt - target_tilt))
        out[:, 2] = np.where(keep, o[:, 2], -vx)
        out[:, 4] = np.where(keep, o[:, 4], 0.0)
        return out, np.stack([tilt, vx, away.astype(np.float64)], axis=1)

    def __repr__(self) -> str:
        return (
            f"PathFollower3D(control_dt={self.control_dt}, max_tilt={self.max_tilt:.3f}, "
            f"lookahead={self.lookahead}, capture={self.capture})"
        )
