"""The car model's trajectory optimization against independent references."""

import math

import numpy as np
import pytest
from scipy.integrate import solve_ivp
from scipy.optimize import lsq_linear

from baselines.car_optimum import car_optimal_tracking, sustained_acceleration
from baselines.lqr import LQR

pytest.importorskip("casadi")


def test_straight_step_between_its_bounds():
    """A step of 1 m along the rolling direction, which cannot be met at once. Upper bound:
    the straight path, a double integrator with bounded acceleration, whose optimum scipy's
    bounded least squares finds exactly (positions are linear in the held accelerations).
    Lower bound: the speed grows at most at ``a_max``, so ``y(t) <= a_max t^2 / 2``."""
    dt, steps, settle, effort = 0.1, 40, 1.0, 1e-4
    reference = np.zeros((steps + 1, 2))
    reference[1:, 1] = 1.0
    result = car_optimal_tracking(reference, dt, settle_time=settle, effort_weight=effort)

    a_max = sustained_acceleration()
    times = np.arange(steps + 1) * dt
    late = np.flatnonzero(times >= settle - 1e-9)
    # y_k = sum_j a_j * (dt^2 / 2 + (k - 1 - j) dt^2) for j < k
    positions = np.zeros((steps + 1, steps))
    for k in range(1, steps + 1):
        j = np.arange(k)
        positions[k, :k] = dt * dt * (0.5 + (k - 1 - j))
    weight = 1.0 / math.sqrt(len(late))
    rows = np.vstack([weight * positions[late], math.sqrt(effort / steps) * np.eye(steps)])
    target = np.concatenate([weight * np.ones(len(late)), np.zeros(steps)])
    straight = lsq_linear(rows, target, bounds=(-a_max, a_max), tol=1e-12)
    upper = np.sqrt(np.mean((positions[late] @ straight.x - 1.0) ** 2))
    lower = np.sqrt(np.mean(np.maximum(0.0, 1.0 - 0.5 * a_max * times[late] ** 2) ** 2))

    assert result["solver_status"] == "optimal"
    assert lower > 0.05
    assert lower <= result["rms_after_settle_m"] <= upper * (1 + 1e-4)


def test_path_obeys_the_car_model_and_the_bounds():
    """The optimized states are those a high-accuracy integrator of the car model gives for
    the optimized accelerations, within the tilt and acceleration bounds."""
    dt, steps = 0.1, 50
    times = np.arange(steps + 1) * dt
    reference = np.stack([0.2 * times, 0.05 * times], axis=1)  # a line nearly across the axle
    max_tilt = math.radians(40.0)
    result = car_optimal_tracking(reference, dt, max_tilt=max_tilt, settle_time=2.0)
    radius = LQR(dt).params.radius
    accel = result["acceleration"]

    def rhs(t, s):
        _, _, h, v, phi, u = s
        a = accel[min(int(t / dt + 1e-9), steps - 1)]
        return [
            -v * math.sin(h) + u * math.cos(h),
            v * math.cos(h) + u * math.sin(h),
            v * math.tan(phi) / radius,
            a[0],
            -u / radius,
            a[1],
        ]

    def ground_velocity(s):
        _, _, h, v, _, u = s
        return np.array([-v * math.sin(h) + u * math.cos(h), v * math.cos(h) + u * math.sin(h)])

    state, centre_accel, turn_part = np.zeros(6), [], []
    for k in range(steps):  # one interval at a time: the acceleration jumps at the instants
        sol = solve_ivp(
            rhs, (k * dt, (k + 1) * dt), state, rtol=1e-10, atol=1e-12, dense_output=True
        )
        # the centre's acceleration at the period's start, by differencing the integrated
        # velocity in the ground frame, resolved along the heading and the axle
        eps = 1e-5
        t0 = k * dt
        a = (ground_velocity(sol.sol(t0 + 2 * eps)) - ground_velocity(sol.sol(t0))) / (2 * eps)
        h = state[2]
        centre_accel.append([a @ [-math.sin(h), math.cos(h)], a @ [math.cos(h), math.sin(h)]])
        turn_part.append(abs(state[3] ** 2 * math.tan(state[4]) / radius))
        state = sol.y[:, -1]
        np.testing.assert_allclose(state, result["state"][k + 1], atol=1e-5)
    # the bound holds for the centre's acceleration, the turn's centripetal part included,
    # and that part is a real share of it on this path
    a_max = sustained_acceleration()
    assert np.hypot(*np.array(centre_accel).T).max() <= a_max * (1 + 1e-3)
    assert max(turn_part) > 0.2 * a_max
    assert np.abs(result["state"][:, 4]).max() <= max_tilt * (1 + 1e-6)
    assert result["rms_after_settle_m"] < 0.01  # 2 s are enough to turn onto this line


def _line_across_the_axle(dt: float, seconds: float):
    from sphere_env.trajectories import Line, evaluate

    trajectory = Line((0.1, 0.0))  # along the axle: the robot must turn 90 deg onto it
    times = np.arange(round(seconds / dt) + 1) * dt
    return trajectory, times, np.array([evaluate(trajectory, t)[:2] for t in times])


@pytest.mark.slow
def test_plan_across_the_axle_replays_on_mujoco():
    """MuJoCo, a second model of the robot, follows the car model's plan onto a line that runs
    along the axle: the turn it makes by rolling sideways and then forward on the tilted axle
    is the one the car model predicts, within 2 cm after 3 s and the tilt near its bound."""
    pytest.importorskip("mujoco")
    from baselines.car_optimum import replay_in_mujoco

    dt = 0.1
    trajectory, _, reference = _line_across_the_axle(dt, 10.0)
    result = car_optimal_tracking(reference, dt)
    replay = replay_in_mujoco(result, trajectory, dt)
    assert result["rms_after_settle_m"] < 0.002
    assert replay["rms_after_settle_m"] < 0.02
    assert math.radians(30.0) < replay["max_tilt_rad"] < math.radians(45.0)
    assert not replay["ended_early"]


def test_replay_exposes_a_plan_the_robot_cannot_follow():
    """A "plan" that rolls sideways along the same line without turning (the axle would tilt
    by 5 rad) is not followed: the replay reports the axle near vertical and the robot far off."""
    pytest.importorskip("mujoco")
    from baselines.car_optimum import replay_in_mujoco

    dt = 0.1
    trajectory, times, reference = _line_across_the_axle(dt, 10.0)
    radius = LQR(dt).params.radius
    state = np.zeros((len(times), 6))
    state[:, :2] = reference
    state[:, 4] = -0.1 * times / radius  # tilt = -(sideways distance) / R
    state[:, 5] = 0.1
    replay = replay_in_mujoco({"state": state}, trajectory, dt)
    assert replay["max_tilt_rad"] > math.radians(60.0)
    assert replay["rms_after_settle_m"] > 0.2


@pytest.mark.parametrize(
    "result, kwargs, match",
    [
        ({}, {}, "result must be"),
        ({"state": np.zeros((5, 4))}, {}, "result must be"),
        ({"state": np.full((5, 6), np.nan)}, {}, "must be finite"),
        ({"state": np.zeros((5, 6))}, {"settle_time": -1.0}, "settle_time must be in"),
        ({"state": np.zeros((5, 6))}, {"control_dt": 0.0}, "control_dt must be in"),
    ],
)
def test_replay_rejects_bad_input(result, kwargs, match):
    pytest.importorskip("mujoco")
    from baselines.car_optimum import replay_in_mujoco
    from sphere_env.trajectories import Line

    args = {"control_dt": 0.1, **kwargs}
    with pytest.raises(ValueError, match=match):
        replay_in_mujoco(result, Line((0.1, 0.0)), **args)
