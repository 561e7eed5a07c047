"""A path follower for the full 3D robot (SphereRoll3D-v1): it turns by tilting its axle.

The decoupled models never yaw. The 3D robot turns like a car whose steering angle is the
axle's tilt: rolling sideways by ``s`` tilts the axle by ``phi = -s / R`` (the lean motor's
decoupled axis, ``x = -R phi``), and rolling forward at ``v`` on a tilted axle turns the
heading at ``v tan(phi) / R`` (checked against MuJoCo in
``tests/baselines/test_follower3d.py``), a car with wheelbase ``R``. A circle of curvature
``k`` is driven at the tilt ``phi = atan(k R)``, with the pendulum leaning as eq. (39) says.

The tilt is not in the observation; the follower integrates it from the sideways velocity
(observation entry 6 in the heading frame), so it is a policy with state, used as
Stable-Baselines3's recurrent policies are: ``action, state = predict(obs, state,
episode_start)``; ``state=None`` starts an episode.

The laws, chosen per robot and step:

- a fixed target (steps): pure pursuit of the target, its curvature ``kappa`` turned into
  the tilt ``atan(kappa R)`` (at most ``max_tilt``) that the lean motor's LQR axis holds;
  when the target lies inside the smallest turning circle (radius ``R / tan(max_tilt)``) the
  robot first rolls straight away from it until it can turn onto it; within ``capture`` m,
  SphereRoll-v1's LQR on the observation as it is;
- a moving reference: the drive axis tracks the reference's speed and its along-track error;
  the lean axis is a linear-quadratic regulator of the car model linearized about straight
  rolling at speed ``V`` -- the decoupled lean axis (tilt = its rolling angle ``q1``, the
  pendulum, their rates) plus the heading error ``theta`` and the lateral error ``d`` to the
  reference's tangent line, ``d theta / dt = -V q1 / R``, ``d d / dt = -V theta + R dq1 / dt``
  -- discretized at the control period, its gain interpolated over a grid in ``V``, the
  smaller of the robot's and the reference's speed;
- a moving reference that runs more than ``enter_heading`` off the rolling direction, or
  lies more than ``enter_lateral`` m off its tangent line, or with the tilt (predicted
  ``guard_time`` s ahead) past ``max_tilt - tilt_guard``: pursuit of the point
  ``max(lookahead, V lookahead_time)`` m ahead of the robot's foot on the path (on the circle
  the reference's velocity and acceleration define), until the heading error, the lateral
  error and the tilt are back below ``leave_heading``, ``leave_lateral`` and
  ``max_tilt - 2 tilt_guard``. Its tilt is pure pursuit's, bounded by
  ``max_tilt - tilt_margin`` and by the tilt whose turn at the robot's rolling speed has a
  lateral acceleration of ``fast_turn_factor * max_lateral_accel`` (a fast robot turns less
  rather than brake on a tilted axle), reached at no more than ``max_tilt_rate`` (``slow_tilt_rate``
  while the robot rolls slower than ``slow_speed``) by a stiffer lean
  LQR (``tilt_lqr``, damped on the tilt rate against overshooting the target) with the
  turn's sideways acceleration fed forward. Its speed is the
  reference's plus the along-track error over ``catch_time``, at most ``max_speed`` (or the
  reference's speed plus ``catch_margin``, if that is more: a reference faster than
  ``max_speed`` is still caught up with) and the speed whose lateral acceleration on the turn
  is ``max_lateral_accel``: the robot slows in tight turns and waits when it is ahead of the
  reference;
- a moving reference whose path runs more than ``backup_heading`` off the rolling direction,
  slower than ``backup_ref_speed`` (``circle_ref_speed`` on a circle), with the robot slower
  than ``backup_gate``: a car's three-point turn (at control periods up to 0.1 s). One arc of
  the tightest turn from rest onto a path along the axle ends a turning radius beside it, so
  the robot first rolls back (level axle, ``backup_speed``) until that turn, onto the path's
  direction, ends ``backup_lead`` m short of the path's tangent line, then holds the turn's
  tilt from the moment it rolls forward again (faster than ``-turn_gate``) until it heads
  within ``turn_done`` of the path, and the pursuit goes on;
- on every moving reference the drive axis's speed error is capped at ``max_speed_error``,
  so that a reference that runs away from rest is caught up with at a bounded acceleration
  (the pendulum, which the acceleration leans, stays well below horizontal), and at
  ``max_overspeed_error`` where the robot rolls faster than wanted, so that it brakes; a torque
  that swings a pendulum further past ``pendulum_soft`` (drive axis, lean axis; rad from
  vertical) fades out, to nothing at ``pendulum_hard``;
- a moving reference within ``align_error`` m and ``align`` rad of the rolling direction:
  the heading-frame LQR unchanged, which tracks the paper's circle as on the decoupled model.
"""

from __future__ import annotations

import numpy as np

from .base import BasePolicy, check_real, decode, weight_vector
from .lqr import LQR, lqr_gain, zero_order_hold

__all__ = ["MOVING_SPEED", "PathFollower3D"]

#: Below this reference speed (m/s) the reference counts as a fixed target.
MOVING_SPEED = 0.02
#: Above this acceleration (m/s^2) a moving reference counts as curved (a circle).
CURVED_ACCEL = 0.01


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
    path_weights : sequence of 6 floats
        Diagonal of the path regulator's ``Q`` on (tilt, pendulum, tilt rate, pendulum rate,
        heading error, lateral error) in rad, rad/s and m; its torque weight is the LQR's.
    capture : float
        Distance to the reference (m) within which the LQR takes over, in (0, inf).

    Notes
    -----
    ``predict(observation, state=None, episode_start=None)`` returns ``(action, state)``;
    pass ``state`` back at the next step, with ``episode_start`` True where an episode has
    just begun (SB3's ``evaluate_policy`` does both). ``state`` has shape ``(n, 5)``: the tilt
    estimate (rad), the last sideways velocity (m/s), the "rolling away" flag of a fixed
    target or the back-up start's phase on a moving reference (1 backing up, 2 turning onto
    the path), the pursuit flag and the rolling direction (+1 forward, -1 backward, 0 not yet
    chosen).

    The constants of the laws (see the module docstring) are attributes set in the
    constructor; a changed ``control_dt``, ``params`` or ``path_weights`` needs a new instance.
    """

    state_size = 5

    def __init__(
        self,
        control_dt: float,
        params=None,
        max_tilt: float = np.radians(40.0),
        path_weights=(1.0, 0.0, 1.0, 0.1, 1.0, 250.0),
        capture: float = 0.15,
    ):
        self.control_dt = check_real(control_dt, "control_dt")
        self.lqr = LQR(self.control_dt, params)
        # the pursuit's lean axis: stiff on the tilt and damped on its rate, against a tilt
        # that overshoots its target past max_tilt (the rate's weight chosen on tuning seeds)
        self.tilt_lqr = LQR(self.control_dt, params, state_weights=(30.0, 0.0, 3.0, 0.1))
        self.axis_model = self.lqr.axis_model
        self.params = self.lqr.params
        self.radius = self.params.radius
        self.max_tilt = check_real(max_tilt, "max_tilt", high=1.2)
        self.path_weights = weight_vector(path_weights, "path_weights", 6)
        self.capture = check_real(capture, "capture")
        self.min_turn_radius = self.radius / np.tan(self.max_tilt)
        # along-track error cap (m) on a moving reference, for a fixed target, and the
        # pseudo-error that rolls the robot away from a target inside its turning circle
        self.path_error_cap, self.target_error_cap, self.away_error = 0.4, 0.1, 0.1
        # rolling away ends when the pursuit circle is this much wider than the tightest turn
        self.enter_away, self.leave_away = 1.1, 1.6
        self.align, self.align_error = np.radians(10.0), 0.06
        # the lateral error and heading error the path regulator acts on are clipped to these
        self.max_lateral, self.max_heading = 0.3, 0.6
        self.angle_per_accel, self.torque_per_accel = self.axis_model.steady_acceleration()
        # pursuit of a point ahead on the path (bounded tilt): entered past these heading and
        # lateral errors, or with the tilt guard_time s ahead past max_tilt - tilt_guard; left
        # for the path regulator below the next ones and max_tilt - 2 tilt_guard
        self.enter_heading, self.leave_heading = np.radians(45.0), np.radians(15.0)
        self.enter_lateral, self.leave_lateral = 0.25, 0.05
        self.tilt_guard = min(np.radians(5.0), 0.125 * self.max_tilt)
        self.guard_time = 0.3
        # the rolling direction flips once the reference runs this far (sine) against it
        self.flip_sine = np.sin(np.radians(15.0))
        # the pursued point: look-ahead (m, s; at least 10 control periods, a gentler pursuit at
        # long periods), at most max_lookahead m and max_lookahead_turn rad of the reference's
        # turn away
        self.lookahead, self.lookahead_time = 0.2, max(1.0, 10.0 * self.control_dt)
        self.max_lookahead, self.max_lookahead_turn = 2.0, 1.2
        # pursuit tilt: at most max_tilt - tilt_margin, approached at a rate (rad/s) of the
        # tilt error over tilt_time, at most max_tilt_rate; tilt error clipped to max_tilt_step
        self.tilt_margin = min(np.radians(10.0), 0.25 * self.max_tilt)
        self.tilt_time, self.max_tilt_rate, self.max_tilt_step = 0.3, 0.5, 0.1
        # while the robot rolls slower than slow_speed (m/s), at up to slow_tilt_rate (rad/s): a
        # robot at rest whose reference starts along its axle rolls sideways with it as it tilts
        # (at 0.15 s, where fast tilting swings the pendulum over, the rate stays max_tilt_rate)
        self.slow_speed = 0.1
        self.slow_tilt_rate = float(np.interp(self.control_dt, [0.1, 0.15], [0.75, 0.5]))
        # pursuit speed (s, m/s), and the drive's speed-error cap on a moving reference
        self.catch_time, self.max_speed = 1.0, 0.4
        # a turn's lateral acceleration (m/s^2): lower at long periods, where the lean loop on
        # a tilted axle can run away in fast turns (the larger shell at 0.15 s)
        self.max_lateral_accel = float(np.interp(self.control_dt, [0.1, 0.15], [0.55, 0.3]))
        # a fast robot turns less instead of braking (braking on a tilted axle swings the drive
        # pendulum over): the pursuit's tilt is also at most the one whose turn at the rolling
        # speed has a lateral acceleration of fast_turn_factor * max_lateral_accel
        self.fast_turn_factor = 1.5
        self.max_speed_error = 0.2
        # the cap on the error of a robot faster than wanted is looser: at max_speed_error the
        # along-track error's pull outweighed it and the robot sped up past the reference until
        # it lost control (fast random circles)
        self.max_overspeed_error = 0.5
        # a reference faster than max_speed is still caught up with, at up to its speed plus
        # catch_margin (m/s): random circles run at up to 0.63 m/s
        self.catch_margin = 0.1
        self.pendulum_soft = np.radians([45.0, 30.0])
        self.pendulum_hard = np.radians([70.0, 63.0])
        # the back-up start (module docstring; m/s, rad, m), chosen on tuning seeds: a faster
        # reference gets away while the robot backs up, but a circle curves back toward it; off
        # at 0.15 s (the speed limits fall linearly to 0), where it tilted more axles too far
        self.backup_gate = 0.05
        self.backup_ref_speed = float(np.interp(self.control_dt, [0.1, 0.15], [0.17, 0.0]))
        self.circle_ref_speed = float(np.interp(self.control_dt, [0.1, 0.15], [0.22, 0.0]))
        self.backup_heading, self.backup_speed, self.backup_lead = np.radians(60.0), 0.25, 0.03
        self.turn_done, self.turn_gate = np.radians(10.0), 0.03
        self.speeds = np.array([0.05, 0.1, 0.2, 0.3, 0.45, 0.6, 0.8])
        self.path_gains = np.array([self._path_gain(v) for v in self.speeds])

    def _path_gain(self, speed: float) -> np.ndarray:
        """Gain of the lean axis + heading + lateral error model at ``speed`` (m/s)."""
        a_c, b_c, _ = self.axis_model.linearized()
        r = self.radius
        a = np.zeros((6, 6))
        a[:4, :4] = a_c
        a[4, 0] = -speed / r  # heading error: the tilt q1 turns the robot at V q1 / R
        a[5, 4], a[5, 2] = -speed, r  # lateral error: heading error and sideways rolling
        b = np.zeros((6, 1))
        b[:4] = b_c
        a_d, b_d = zero_order_hold(a, b, self.control_dt)
        q = np.diag(self.path_weights)
        return lqr_gain(a_d, b_d, q, np.array([[self.lqr.torque_weight]]))[0]

    def _torque_with_state(self, obs, state):
        obs64 = obs.astype(np.float64)
        modified, new_state, on_path = self._virtual_observation(obs64, state)
        tau = self.lqr.torque(modified)
        pursue = new_state[:, 3] > 0.5
        if pursue.any():  # the lean axis holds the pursuit's tilt with its own, stiffer LQR
            tau[pursue, 1] = self.tilt_lqr.torque(modified[pursue])[:, 1]
        if on_path.any():
            tau[on_path, 1] = self._path_lean(obs64[on_path], new_state[on_path, 0])
        # pendulum guard on a moving reference: a torque that swings a pendulum further past
        # pendulum_soft (rad from vertical; drive axis, lean axis) fades out, to nothing at
        # pendulum_hard
        moving = new_state[:, 4] != 0.0
        angle = np.arctan2(obs64[:, [8, 10]], obs64[:, [9, 11]])
        soft, hard = self.pendulum_soft, self.pendulum_hard
        fade = np.clip((hard - np.abs(angle)) / (hard - soft), 0.0, 1.0)
        further = (tau * angle > 0.0) & moving[:, None]
        tau = np.where(further, tau * fade, tau)
        return tau, new_state

    def _path_lean(self, o: np.ndarray, tilt: np.ndarray) -> np.ndarray:
        """Lean torque of the path regulator, in a frame mirrored so that the path runs ahead."""
        r = self.radius
        vrx, vry = o[:, 6] + o[:, 2], o[:, 7] + o[:, 3]
        speed = np.hypot(vrx, vry)
        m = np.where(vry >= 0.0, 1.0, -1.0)  # mirrored frame: x', y' -> m x', m y'
        ux, uy = m * vrx / speed, m * vry / speed
        ex, ey, ax, ay = m * o[:, 0], m * o[:, 1], m * o[:, 4], m * o[:, 5]
        heading_error = np.arctan2(-ux, uy)
        lateral_error = ex * uy - ey * ux
        curvature = (ux * ay - uy * ax) / np.maximum(speed, 0.05) ** 2  # counterclockwise
        steady_tilt = np.clip(curvature * r, -self.max_tilt, self.max_tilt)
        st = decode(o, self.axis_model)
        lean = np.arctan2(m * st.s[:, 1], st.c[:, 1])  # pendulum from vertical, lean axis
        lean_rate = m * st.pend_rate[:, 1]
        tilt_m, tilt_rate = m * tilt, m * st.rate[:, 1]
        # feed-forward of the reference's sideways acceleration, as the LQR's
        accel = ax / (self.axis_model.ground_sign[1] * r)
        lean_d, tau_d = self.angle_per_accel * accel, self.torque_per_accel * accel
        x = np.stack(
            [
                tilt_m - steady_tilt,
                tilt_m - steady_tilt + lean - lean_d,
                tilt_rate,
                tilt_rate + lean_rate,
                np.clip(heading_error, -self.max_heading, self.max_heading),
                np.clip(lateral_error, -self.max_lateral, self.max_lateral),
            ],
            axis=1,
        )
        # scheduled on the robot's own speed (the tilt turns it at that speed), at most the path's
        rolling = np.minimum(np.abs(o[:, 7]), speed)
        gain = np.stack(
            [np.interp(rolling, self.speeds, self.path_gains[:, j]) for j in range(6)], axis=1
        )
        return m * (tau_d - np.sum(gain * x, axis=1))

    def _virtual_observation(self, o: np.ndarray, state: np.ndarray):
        """The observation the inner LQR acts on, and the next state."""
        radius, dt = self.radius, self.control_dt
        vx, vy = o[:, 6], o[:, 7]
        # tilt = -(sideways displacement) / R, trapezoid rule over the last step
        tilt = state[:, 0] - dt * (state[:, 1] + vx) / (2.0 * radius)
        ex, ey = o[:, 0], o[:, 1]
        vrx, vry = vx + o[:, 2], vy + o[:, 3]
        speed_ref = np.hypot(vrx, vry)
        moving = speed_ref > MOVING_SPEED
        ux, uy = vrx / np.maximum(speed_ref, 1e-9), vry / np.maximum(speed_ref, 1e-9)

        # slot 2: the back-up phase after a moving reference (slot 4 != 0), else the away flag
        last = state[:, 4]
        last_phase = np.where(last != 0.0, state[:, 2], 0.0)
        was_away = (state[:, 2] > 0.5) & (last == 0.0)
        # fixed target: pursue it; roll away first when it is inside the turning circle
        dist2 = ex * ex + ey * ey
        pursuit_radius = dist2 / np.maximum(2.0 * np.abs(ex), 1e-9)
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

        # moving reference: the drive axis tracks its speed and along-track error
        along = ex * ux + ey * uy
        # roll the way the reference runs; keep the last way until it runs clearly against it
        direction = np.where(
            (last != 0.0) & (last * uy > -self.flip_sine * speed_ref),
            np.sign(last),
            np.where(uy >= 0.0, 1.0, -1.0),
        )
        # a maneuver onto the path (backing up, then turning) keeps its rolling direction
        direction = np.where(moving & (last_phase >= 1.0), last, direction)
        heading_error = np.arctan2(np.abs(ux), direction * uy)
        lateral_error = np.abs(ex * uy - ey * ux)
        guard = self.max_tilt - self.tilt_guard
        was_pursuing = state[:, 3] > 0.5
        enter = (
            (heading_error > self.enter_heading)
            | (lateral_error > self.enter_lateral)
            | (np.abs(tilt - self.guard_time * vx / self.radius) > guard)
        )
        leave = (
            (heading_error < self.leave_heading)
            & (lateral_error < self.leave_lateral)
            & (np.abs(tilt) < guard - self.tilt_guard)
        )
        pursue = moving & (enter | (was_pursuing & ~leave))
        pursuit_tilt, pursuit_speed = self._pursuit(o, tilt, direction, along)
        pursuit_tilt, pursuit_speed, phase = self._back_up_start(
            o, last_phase, pursue, direction, speed_ref, ux, uy, pursuit_tilt, pursuit_speed
        )
        path_forward = direction * np.clip(along, -self.path_error_cap, self.path_error_cap)
        forward = np.where(moving, np.where(pursue, 0.0, path_forward), forward)
        # the speed error is capped too: a reference that runs away from rest is caught up with
        # at a bounded acceleration, the pendulum well below horizontal
        speed_err = np.where(pursue, direction * pursuit_speed, direction * speed_ref) - vy
        speed_err = direction * np.clip(
            direction * speed_err, -self.max_overspeed_error, self.max_speed_error
        )
        vel_err = np.where(moving, speed_err, vel_err)
        path_accel = direction * (o[:, 4] * ux + o[:, 5] * uy)
        accel = np.where(moving, path_accel, accel)
        target_tilt = np.where(
            pursue, pursuit_tilt, np.clip(-np.arctan(kappa * radius), -self.max_tilt, self.max_tilt)
        )

        aligned = moving & (np.abs(vrx) <= np.abs(vry) * np.tan(self.align))
        near = np.where(
            moving, aligned & (np.sqrt(dist2) < self.align_error), np.sqrt(dist2) < self.capture
        )
        out = o.copy()
        keep = near & ~pursue  # the LQR on the observation as it is, else the laws above
        out[:, 1] = np.where(keep, ey, forward)
        out[:, 3] = np.where(keep, o[:, 3], vel_err)
        out[:, 5] = np.where(keep, o[:, 5], accel)
        # lean axis: hold the target tilt (a lateral "position" R * tilt), no sideways drift
        # in pursuit the lean axis tracks a tilt rate toward the target tilt, bounded
        rate_cap = np.where(np.abs(vy) < self.slow_speed, self.slow_tilt_rate, self.max_tilt_rate)
        tilt_rate = np.clip((target_tilt - tilt) / self.tilt_time, -rate_cap, rate_cap)
        tilt_step = np.clip(tilt - target_tilt, -self.max_tilt_step, self.max_tilt_step)
        out[:, 0] = np.where(keep, ex, radius * np.where(pursue, tilt_step, tilt - target_tilt))
        out[:, 2] = np.where(keep, o[:, 2], np.where(pursue, -radius * tilt_rate, 0.0) - vx)
        # a turn at the target tilt accelerates the centre sideways: fed forward, as on a path
        turn_accel = np.where(pursue, -vy * vy * np.tan(target_tilt) / radius, 0.0)
        out[:, 4] = np.where(keep, o[:, 4], turn_accel)
        on_path = moving & ~keep & ~pursue
        new_state = np.stack(
            [tilt, vx, np.where(moving, phase, away), pursue, np.where(moving, direction, 0.0)],
            axis=1,
        ).astype(np.float64)
        return out, new_state, on_path

    def _back_up_start(
        self, o, phase, pursue, direction, speed_ref, ux, uy, pursuit_tilt, pursuit_speed
    ):
        """The back-up start: pursuit's tilt and speed where it backs up or turns onto the
        path, and the maneuver's phase (0 none, 1 backing up, 2 turning onto the path).

        A single arc of the tightest turn from rest onto a path that runs along the axle ends a
        turning radius beside it. Rolling back first by the distance at which that arc ends on
        the path's tangent line (for a path at ``a`` from the rolling direction, ``r tan(a/2)``
        with ``r`` the turning radius) lets the turn end on the path instead. ``(ux, uy)``: the
        reference's direction; ``pursue`` holds only where the reference moves.
        """
        ex, ey, vy = o[:, 0], o[:, 1], o[:, 7]
        largest_tilt = self.max_tilt - self.tilt_margin
        tightest_radius = self.radius / np.tan(largest_tilt)
        # the tightest turn from the rolling direction (0, direction) onto the path's (ux, uy),
        # counterclockwise if turn > 0: where it ends, and how far past the tangent line
        turn = np.arctan2(-direction * ux, direction * uy)
        side = np.where(turn >= 0.0, 1.0, -1.0)
        end_x = side * tightest_radius * (uy - direction)
        end_y = -side * tightest_radius * ux
        past = -side * (-uy * (end_x - ex) + ux * (end_y - ey))
        curved = np.hypot(o[:, 4], o[:, 5]) > CURVED_ACCEL  # a circle, not a line
        start = (
            (phase == 0.0)
            & (np.abs(turn) > self.backup_heading)
            & (past > 0.0)
            & (np.abs(vy) < self.backup_gate)
            & (speed_ref < np.where(curved, self.circle_ref_speed, self.backup_ref_speed))
        )
        backing = pursue & (start | ((phase == 1.0) & (past > self.backup_lead)))
        turning = pursue & ~backing & (phase >= 1.0) & (np.abs(turn) > self.turn_done)
        # the turn's tilt only once the robot rolls forward again: tilted while it still rolls
        # back, it would turn away from the path
        turn_tilt = side * direction * largest_tilt
        rolls_on = direction * vy > -self.turn_gate
        pursuit_speed = np.where(backing, -self.backup_speed, pursuit_speed)
        pursuit_tilt = np.where(backing, 0.0, pursuit_tilt)
        pursuit_tilt = np.where(turning, np.where(rolls_on, turn_tilt, 0.0), pursuit_tilt)
        return pursuit_tilt, pursuit_speed, np.where(backing, 1.0, np.where(turning, 2.0, 0.0))

    def _pursuit(self, o, tilt, direction, along):
        """Tilt and speed that pursue a point ahead on the moving reference's path.

        The point lies ``max(lookahead, speed * lookahead_time)`` m ahead of the reference,
        on the circle its velocity and acceleration define (a line without acceleration).
        The tilt is pure pursuit's, bounded by ``max_tilt``: the tightest turn toward the point
        when it lies behind the robot's rolling direction.
        """
        radius = self.radius
        vrx, vry = o[:, 6] + o[:, 2], o[:, 7] + o[:, 3]
        ax, ay = o[:, 4], o[:, 5]
        speed = np.maximum(np.hypot(vrx, vry), MOVING_SPEED)
        omega = (vrx * ay - vry * ax) / speed**2  # the reference's turn rate, counterclockwise
        # the point lookahead m past the robot's foot on the path, which lies along m behind
        # the reference
        ahead = np.maximum(self.lookahead, speed * self.lookahead_time) - along
        horizon = np.clip(ahead, -self.max_lookahead, self.max_lookahead) / speed
        limit = self.max_lookahead_turn / np.maximum(np.abs(omega), 1e-9)
        horizon = np.clip(horizon, -limit, limit)
        turn = omega * horizon
        small = np.abs(turn) < 1e-6
        safe = np.where(small, 1.0, omega)
        s = np.where(small, horizon, np.sin(turn) / safe)
        c = np.where(small, 0.5 * omega * horizon**2, (1.0 - np.cos(turn)) / safe)
        px = o[:, 0] + s * vrx - c * vry
        py = o[:, 1] + s * vry + c * vrx
        kappa = 2.0 * px / np.maximum(px * px + py * py, 0.05**2)
        largest_tilt = self.max_tilt - self.tilt_margin
        tightest = np.tan(largest_tilt) / radius
        kappa = np.where(direction * py < 0.0, np.where(px >= 0.0, 1.0, -1.0) * tightest, kappa)
        fast_turn = self.fast_turn_factor * self.max_lateral_accel * radius
        bound = np.minimum(largest_tilt, np.arctan(fast_turn / np.maximum(o[:, 7] ** 2, 1e-6)))
        target = np.clip(-np.arctan(kappa * radius), -bound, bound)
        fastest = np.maximum(self.max_speed, speed + self.catch_margin)
        wanted = np.clip(speed + along / self.catch_time, 0.0, fastest)
        curvature = np.tan(np.maximum(np.abs(target), np.abs(tilt))) / radius
        turn_speed = np.sqrt(self.max_lateral_accel / np.maximum(curvature, 1e-9))
        return target, np.minimum(wanted, turn_speed)

    def __repr__(self) -> str:
        return (
            f"PathFollower3D(control_dt={self.control_dt}, max_tilt={self.max_tilt:.3f}, "
            f"path_weights={self.path_weights.tolist()}, capture={self.capture})"
        )
