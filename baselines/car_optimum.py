"""The best path tracking the 3D robot's car model allows: a reference for the 3D follower.

:class:`~baselines.PathFollower3D` steers the 3D robot as a car whose steering angle is the
axle's tilt. :func:`car_optimal_tracking` solves, for one episode, the trajectory optimization
of that car with the whole reference known in advance::

    minimize    mean_{t_k >= settle} |p_k - r_k|^2  (+ a small effort term)
    subject to  x' = -v sin h + u cos h,   y' = v cos h + u sin h
                h' = v tan(phi) / R,       phi' = -u / R
                v' = a_drive,              u' = a_lean
                |(a_drive + u h', a_lean - v h')| <= a_max,   |phi| <= max_tilt
                at rest at the path's start, heading 0, axle level

with ``v`` the rolling speed along the heading ``(-sin h, cos h)``, ``u`` the sideways rolling
speed along the axle ``(cos h, sin h)`` (which tilts it: ``phi = -s / R``, the lean motor's
decoupled axis) and ``a_max`` the acceleration the decoupled model sustains with its pendulum
at ``max_pendulum`` from the vertical (its linearized steady state; the motor torque then is
well inside its bound). The bounded vector is the centre's acceleration in the ground frame,
resolved along the heading and the axle: one pendulum leans for both axes, so the bound is on
the norm, and a turn's centripetal part ``v h'`` counts, because the pendulum leans for it as
for any sideways acceleration (the paper's eq. (39)). The turning law and that lean are
checked against MuJoCo in the follower's tests. The pendulum's own dynamics are left out, so
the robot accelerates at will within ``a_max``: this is an optimistic bound on what any
controller reaches on that episode, not a plan the robot can always replay. It is transcribed by
multiple shooting at the control period (RK4 with the accelerations held) and solved with
CasADi and IPOPT from a guess that sits on the reference (rolling forward along it, and where
that leaves an error, backward); the problem is not convex, so it is the better of two local
optima.

:func:`replay_in_mujoco` checks a solution on the full robot: SphereRoll3D-v1's LQR tracks the
planned positions, velocities and accelerations as its reference, in the robot's heading frame
(the robot's ground position and heading taken from the env), so that the plan's sideways
rolling tilts the axle and its tilt turns the robot as planned. Where the replay meets the
error the plan promises, a controller that knows the path in advance reaches it on MuJoCo;
where it does not, the plan leans on what the car model leaves out.
"""

from __future__ import annotations

import math

import numpy as np

from .base import AxisModel, check_real

__all__ = [
    "car_model",
    "car_optimal_tracking",
    "inertial_acceleration",
    "replay_in_mujoco",
    "sustained_acceleration",
]


def sustained_acceleration(params=None, max_pendulum: float = math.radians(45.0)) -> float:
    """Ground acceleration (m/s^2) the decoupled axis sustains with its pendulum held at
    ``max_pendulum`` rad (linear steady state), at most the one its torque bound allows."""
    return _sustained(AxisModel(params, "rolling"), max_pendulum)


def _sustained(model: AxisModel, max_pendulum: float) -> float:
    angle, torque = model.steady_acceleration()  # per unit rolling acceleration (rad/s^2)
    rolling = min(max_pendulum / abs(angle), model.params.max_torque / abs(torque))
    return float(rolling * model.params.radius)


def car_model(params=None, max_pendulum: float = math.radians(45.0)) -> tuple[float, float]:
    """``(radius, a_max)``: all of the robot that the car model sees. Robots that share them
    (both masses scaled alike, say) have the same optimum."""
    model = AxisModel(params, "rolling")
    return float(model.params.radius), _sustained(model, max_pendulum)


def inertial_acceleration(state, control, radius, tan=np.tan):
    """The centre's acceleration (m/s^2) along the heading and along the axle: the held
    accelerations plus the turn's part, ``(a_drive + u h', a_lean - v h')`` with
    ``h' = v tan(phi) / R``. ``state``: rows ``x, y, h, v, phi, u``, a column per instant;
    ``control``: rows drive, lean; ``tan``: ``casadi.tan`` for CasADi expressions."""
    v, phi, u = state[3, :], state[4, :], state[5, :]
    turn_rate = v * tan(phi) / radius
    return control[0, :] + u * turn_rate, control[1, :] - v * turn_rate


def _rhs(state, control, radius):
    import casadi as ca

    x, y, h, v, phi, u = (state[i] for i in range(6))
    return ca.vertcat(
        -v * ca.sin(h) + u * ca.cos(h),
        v * ca.cos(h) + u * ca.sin(h),
        v * ca.tan(phi) / radius,
        control[0],
        -u / radius,
        control[1],
    )


def car_optimal_tracking(
    reference: np.ndarray,
    control_dt: float,
    params=None,
    max_tilt: float = math.radians(40.0),
    settle_time: float = 3.0,
    max_pendulum: float = math.radians(45.0),
    effort_weight: float = 1e-4,
    good_enough: float = 0.005,
) -> dict:
    """Best car-model tracking of ``reference`` (positions at ``t_k = k control_dt``).

    Parameters
    ----------
    reference : ndarray, shape (N + 1, 2)
        Reference positions (m) at the control instants; the car starts at rest at
        ``reference[0]``, heading along the ground y axis with its axle level.
    control_dt : float
        Control period (s).
    params : SphereParams or dict or None
        The robot (default: the paper's); its radius and sustained acceleration.
    max_tilt : float
        Tilt bound (rad), the follower's ``max_tilt``.
    settle_time : float
        The error is scored from this time (s) on, as the follower study scores paths.
    max_pendulum : float
        Pendulum angle (rad) that bounds the sustained acceleration.
    effort_weight : float
        Weight of the mean squared acceleration in the cost (m^2 per (m/s^2)^2).
    good_enough : float
        RMS (m) below which the second initial guess is not tried.

    Returns
    -------
    dict
        ``position`` (N + 1, 2), ``state`` (N + 1, 6: ``x, y, h, v, phi, u``),
        ``acceleration`` (N, 2: drive, lean; held over each period), ``rms_after_settle_m``
        (RMS error over ``t_k >= settle_time``),
        ``rms_m`` (over the whole episode), ``max_acceleration`` (m/s^2) and ``solver_status``.
    """
    import casadi as ca

    reference = np.asarray(reference, dtype=float)
    steps = len(reference) - 1
    control_dt = check_real(control_dt, "control_dt")
    radius, a_max = car_model(params, max_pendulum)
    late = np.arange(steps + 1) * control_dt >= settle_time - 1e-9

    opti = ca.Opti()
    states = opti.variable(6, steps + 1)
    controls = opti.variable(2, steps)
    h = control_dt
    for k in range(steps):
        xk, uk = states[:, k], controls[:, k]
        k1 = _rhs(xk, uk, radius)
        k2 = _rhs(xk + 0.5 * h * k1, uk, radius)
        k3 = _rhs(xk + 0.5 * h * k2, uk, radius)
        k4 = _rhs(xk + h * k3, uk, radius)
        opti.subject_to(states[:, k + 1] == xk + h / 6.0 * (k1 + 2 * k2 + 2 * k3 + k4))
    start = np.array([reference[0, 0], reference[0, 1], 0.0, 0.0, 0.0, 0.0])
    opti.subject_to(states[:, 0] == start)
    # one pendulum leans for both axes: the norm of the centre's acceleration is bounded, the
    # turn's centripetal part included (held accelerations, states at each period's start)
    forward, sideways = inertial_acceleration(states[:, :-1], controls, radius, tan=ca.tan)
    opti.subject_to(forward**2 + sideways**2 <= a_max**2)
    opti.subject_to(opti.bounded(-max_tilt, states[4, :], max_tilt))
    error = states[:2, :].T - reference
    cost = ca.sumsqr(error[np.flatnonzero(late), :]) / max(int(late.sum()), 1)
    cost += effort_weight * ca.sumsqr(controls) / steps
    opti.minimize(cost)

    opti.solver(
        "ipopt",
        {"print_time": False},
        {"print_level": 0, "max_iter": 3000, "tol": 1e-9, "sb": "yes"},
    )
    # guesses on the reference at its speed, rolling forward along its motion, then backward;
    # the second is tried only where the first leaves an error worth the solve
    velocity = np.gradient(reference, control_dt, axis=0)
    speed = np.hypot(velocity[:, 0], velocity[:, 1])
    heading = np.unwrap(np.arctan2(-velocity[:, 0], velocity[:, 1]))
    best = None
    for reverse in (False, True):
        guess = np.zeros((6, steps + 1))
        guess[0], guess[1] = reference[:, 0], reference[:, 1]
        guess[2] = heading + (np.pi if reverse else 0.0)
        guess[3] = -speed if reverse else speed
        opti.set_initial(states, guess)
        opti.set_initial(controls, 0.0)
        try:
            solution, status = opti.solve(), "optimal"
        except RuntimeError:  # keep the last iterate, and say so
            solution, status = opti.debug, "not converged"
        trajectory = np.asarray(solution.value(states)).T
        err = np.linalg.norm(trajectory[:, :2] - reference, axis=1)
        score = float(np.sqrt(np.mean(err[late] ** 2)))
        if best is None or score < best[0]:
            accel = np.asarray(solution.value(controls)).T.reshape(steps, 2)
            best = (score, trajectory, accel, err, status)
        if best[0] < good_enough:
            break
    score, trajectory, accel, err, status = best
    return {
        "position": trajectory[:, :2],
        "state": trajectory,
        "acceleration": accel,
        "rms_after_settle_m": score,
        "rms_m": float(np.sqrt(np.mean(err**2))),
        "max_acceleration": a_max,
        "solver_status": status,
    }


def replay_in_mujoco(
    result: dict,
    trajectory,
    control_dt: float,
    params=None,
    settle_time: float = 3.0,
) -> dict:
    """Replay a :func:`car_optimal_tracking` solution on the MuJoCo robot.

    Parameters
    ----------
    result : dict
        A solution of :func:`car_optimal_tracking` on ``trajectory``'s positions at
        ``t_k = k control_dt``.
    trajectory : Trajectory
        The reference the solution tracks (its env task).
    control_dt : float
        The solution's grid (s), also the replay's control period.
    params : SphereParams or dict or None
        The robot (default: the paper's), as the solution was made for.
    settle_time : float
        The error is scored from this time (s) on.

    Returns
    -------
    dict
        ``rms_after_settle_m`` (the env's tracking error; ``inf`` if the episode ended before
        ``settle_time``), ``rms_m``, ``final_error_m``, ``max_tilt_rad`` (the axle's largest
        tilt) and ``ended_early`` (MuJoCo unstable).
    """
    import gymnasium as gym

    import sphere_env  # noqa: F401  (registers the ids)
    from sphere_env.checks import nonnegative

    from .lqr import LQR

    control_dt = check_real(control_dt, "control_dt")
    settle_time = nonnegative(settle_time, "settle_time")
    try:
        state = np.asarray(result["state"], dtype=float)
    except (KeyError, TypeError, ValueError):
        state = None
    if state is None or state.ndim != 2 or state.shape[0] < 2 or state.shape[1] != 6:
        raise ValueError(
            "result must be a car_optimal_tracking solution: its 'state' of shape (N + 1, 6), "
            "N >= 1"
        )
    if not np.all(np.isfinite(state)):
        raise ValueError("result's 'state' must be finite")
    steps = len(state) - 1
    h, v, u = state[:, 2], state[:, 3], state[:, 5]
    # the plan's ground velocity, and its acceleration by central differences
    velocity = np.stack([-v * np.sin(h) + u * np.cos(h), v * np.cos(h) + u * np.sin(h)], axis=1)
    acceleration = np.gradient(velocity, control_dt, axis=0)
    kwargs = {} if params is None else {"params": params}
    env = gym.make(
        "SphereRoll3D-v1",
        task=trajectory,
        control_dt=control_dt,
        episode_time=steps * control_dt,
        **kwargs,
    )
    policy = LQR(control_dt, params)
    try:
        obs, info = env.reset(seed=0)
        errors, tilts, ended = [info["tracking_error"]], [abs(info["axle_tilt"])], False
        for k in range(steps):
            heading = info["heading"]
            cos, sin = math.cos(heading), math.sin(heading)
            to_heading = np.array([[cos, sin], [-sin, cos]])  # ground -> heading frame (x' axle)
            virtual = obs.copy()
            virtual[0:2] = to_heading @ (state[k, :2] - info["position"])
            virtual[2:4] = to_heading @ velocity[k] - obs[6:8]
            virtual[4:6] = to_heading @ acceleration[k]
            action, _ = policy.predict(virtual)
            obs, _, terminated, truncated, info = env.step(action)
            errors.append(info["tracking_error"])
            tilts.append(abs(info["axle_tilt"]))
            if terminated or truncated:
                ended = bool(terminated)  # the 3D env terminates only when MuJoCo fails
                break
    finally:
        env.close()
    # an unstable MuJoCo step may leave non-finite figures: they count as an unbounded error
    err = np.nan_to_num(np.asarray(errors), nan=math.inf)
    late = err[np.arange(len(err)) * control_dt >= settle_time]  # as the follower study
    return {
        "rms_after_settle_m": float(np.sqrt(np.mean(late**2))) if len(late) else math.inf,
        "rms_m": float(np.sqrt(np.mean(err**2))),
        "final_error_m": float(err[-1]),
        "max_tilt_rad": float(np.max(np.nan_to_num(np.asarray(tilts), nan=math.pi / 2))),
        "ended_early": ended,
    }
