"""Path tracking the full 3D robot reaches on MuJoCo: a feasible bound for the follower.

:func:`baselines.car_optimum.car_optimal_tracking` says what the car model reaches; it leaves
the pendulum's swing out, so on paths that start along the axle its plans can tip the robot
over when replayed. :func:`mujoco_sampling_tracking` asks MuJoCo itself. With the whole
reference known in advance it runs a receding-horizon cross-entropy method on the MuJoCo
model of the robot: at each control period it samples ``samples`` torque sequences over the
next ``horizon`` s (one torque pair per control period, within the motors' bounds), rolls each
out on a copy of the robot (MuJoCo's threaded ``rollout``, at ``plan_physics_dt``), keeps the
best eighth by

    sum_k w_k |p_k - r_k|^2 + tilt_weight sum_k max(0, |tilt_k| - max_tilt)^2
    + effort_weight sum |a|^2          (w_k = 1 from settle_time on, early_weight before)

and refits the sampling mean and spread to them, ``iterations`` times; the first torque pair
of the final mean drives the env (SphereRoll3D-v1, its own physics step), the rest warm-starts
the next period. The episode the env records is then a real MuJoCo trajectory under the torque
bound: its error is reachable, an upper bound on the best tracking of that path. The car-model
optimum is an optimistic one; the truth lies between them. The method is a local, sampled
search: more samples, iterations or a longer horizon can only be expected to lower the bound.
"""

from __future__ import annotations

import math

import numpy as np

from sphere_env.checks import integer, nonnegative

from .base import check_real

__all__ = ["mujoco_sampling_tracking"]


def _axle_tilt(qpos: np.ndarray) -> np.ndarray:
    """The axle's tilt above the horizontal (rad) from the shell's quaternion, as the env's
    ``info["axle_tilt"]``."""
    w, x, y, z = (qpos[..., i] for i in range(3, 7))
    norm2 = w * w + x * x + y * y + z * z
    return np.arcsin(np.clip(2.0 * (x * z - w * y) / norm2, -1.0, 1.0))


def mujoco_sampling_tracking(
    task,
    seed: int,
    control_dt: float,
    params=None,
    *,
    episode_time: float | None = None,
    horizon: float = 1.0,
    samples: int = 16,
    iterations: int = 2,
    max_tilt: float = math.radians(40.0),
    settle_time: float = 3.0,
    early_weight: float = 0.2,
    tilt_weight: float = 50.0,
    effort_weight: float = 1e-3,
    plan_physics_dt: float = 0.005,
    rng_seed: int = 0,
) -> dict:
    """Track one SphereRoll3D-v1 episode by sampling-based predictive control on MuJoCo.

    Parameters
    ----------
    task : str or Trajectory
        The env's ``task`` (``"line"``, ``"circle"``, ... or a trajectory object).
    seed : int
        The env's reset seed, which draws a random task's path.
    control_dt : float
        The control period (s), in (0, inf); ``plan_physics_dt`` must divide it.
    params : SphereParams or dict or None
        The robot (default: the paper's).
    episode_time : float or None
        The env's ``episode_time`` (s; default the task's).
    horizon : float
        Planning horizon (s), in (0, inf); at least one control period.
    samples : int
        Torque sequences sampled per iteration, at least 8.
    iterations : int
        Cross-entropy refits per control period, at least 1.
    max_tilt : float
        Tilt (rad) past which the cost penalizes the axle, in (0, 1.5].
    settle_time : float
        Time (s) from which errors count fully and the RMS is scored, >= 0.
    early_weight, tilt_weight, effort_weight : float
        Cost weights (>= 0): errors before ``settle_time``, tilt past ``max_tilt``, torque.
    plan_physics_dt : float
        MuJoCo's step (s) in the planning rollouts, in (0, control_dt].
    rng_seed : int
        Seed of the sampling, >= 0.

    Returns
    -------
    dict
        ``rms_after_settle_m`` (the env's tracking error over ``t >= settle_time``, ``inf``
        if the episode ended before), ``rms_m``, ``final_error_m``, ``max_tilt_rad`` (the
        axle's largest tilt), ``actions`` (the env actions applied, float32, shape (N, 2)),
        ``errors`` (the env's tracking error at t = 0 and after each step), ``ended_early``
        (MuJoCo unstable).
    """
    import gymnasium as gym
    import mujoco
    from mujoco import rollout

    import sphere_env  # noqa: F401  (registers the ids)
    from sphere_env.robot3d.mjcf import build_model
    from sphere_env.trajectories import evaluate

    seed = integer(seed, "seed", 0)
    control_dt = check_real(control_dt, "control_dt")
    horizon = check_real(horizon, "horizon")
    samples = integer(samples, "samples", 8)
    iterations = integer(iterations, "iterations", 1)
    max_tilt = check_real(max_tilt, "max_tilt", high=1.5)
    settle_time = nonnegative(settle_time, "settle_time")
    early_weight = nonnegative(early_weight, "early_weight")
    tilt_weight = nonnegative(tilt_weight, "tilt_weight")
    effort_weight = nonnegative(effort_weight, "effort_weight")
    plan_physics_dt = check_real(plan_physics_dt, "plan_physics_dt", high=control_dt)
    rng_seed = integer(rng_seed, "rng_seed", 0)
    substeps = round(control_dt / plan_physics_dt)
    if abs(substeps * plan_physics_dt - control_dt) > 1e-9 * control_dt:
        raise ValueError(
            f"plan_physics_dt must divide control_dt ({control_dt:g} s), got {plan_physics_dt!r}"
        )
    kwargs = {} if params is None else {"params": params}
    if episode_time is not None:
        kwargs["episode_time"] = episode_time
    env = gym.make("SphereRoll3D-v1", task=task, control_dt=control_dt, **kwargs)
    _, info = env.reset(seed=seed)
    robot = env.unwrapped
    steps = robot.max_steps
    plan_steps = max(1, round(horizon / control_dt))
    model = build_model(robot.params, plan_physics_dt)
    data = mujoco.MjData(model)
    spec = mujoco.mjtState.mjSTATE_FULLPHYSICS
    start = np.empty(mujoco.mj_stateSize(model, spec))
    # the reference at every control instant the plans reach (past the episode's end too)
    times = np.arange(1, steps + plan_steps + 1) * control_dt
    reference = np.array([evaluate(robot.trajectory, t)[:2] for t in times])
    weight = np.where(times >= settle_time, 1.0, early_weight)
    rng = np.random.default_rng(rng_seed)
    elite = max(2, samples // 8)
    mean = np.zeros((plan_steps, 2))
    # the env's record, its first row at t = 0 (as the follower study records episodes)
    actions, errors, tilts = [], [float(info["tracking_error"])], [abs(float(info["axle_tilt"]))]
    ended_early = False
    for k in range(steps):
        # the plan starts from the env's exact state
        data.qpos[:] = robot.mj_data.qpos
        data.qvel[:] = robot.mj_data.qvel
        data.time = robot.mj_data.time
        mujoco.mj_forward(model, data)
        mujoco.mj_getState(model, data, start, spec)
        spread = np.full((plan_steps, 2), 0.4)
        window = slice(k, k + plan_steps)
        for _ in range(iterations):
            candidates = mean + spread * rng.standard_normal((samples, plan_steps, 2))
            candidates = np.clip(candidates, -1.0, 1.0)
            candidates[0] = np.clip(mean, -1.0, 1.0)  # the warm start itself competes
            torque = np.repeat(candidates, substeps, axis=1) * robot.params.max_torque
            states, _ = rollout.rollout(model, data, np.repeat(start[None], samples, 0), torque)
            # FULLPHYSICS state: time, then qpos; one row per physics step
            qpos = states[:, substeps - 1 :: substeps, 1 : 1 + model.nq]
            error2 = np.sum((qpos[..., :2] - reference[None, window]) ** 2, axis=-1)
            over = np.maximum(np.abs(_axle_tilt(qpos)) - max_tilt, 0.0)
            cost = (
                error2 @ weight[window]
                + tilt_weight * np.sum(over**2, axis=1)
                + effort_weight * np.sum(candidates**2, axis=(1, 2))
            )
            cost = np.where(np.isfinite(cost), cost, np.inf)
            best = candidates[np.argsort(cost)[:elite]]
            mean, spread = best.mean(axis=0), np.maximum(best.std(axis=0), 0.05)
        action = np.clip(mean[0], -1.0, 1.0).astype(np.float32)
        _, _, terminated, truncated, info = env.step(action)
        actions.append(action)
        errors.append(float(info["tracking_error"]))
        tilts.append(abs(float(info["axle_tilt"])))
        mean = np.vstack([mean[1:], mean[-1:]])
        if terminated:
            ended_early = True
            break
        if truncated:
            break
    env.close()
    errors_arr = np.array(errors)
    late = errors_arr[np.arange(len(errors_arr)) * control_dt >= settle_time]
    return {
        "rms_after_settle_m": float(np.sqrt(np.mean(late**2)))
        if len(late) and not ended_early
        else math.inf,
        "rms_m": float(np.sqrt(np.mean(errors_arr**2))),
        "final_error_m": float(errors_arr[-1]),
        "max_tilt_rad": float(max(tilts)),
        "actions": np.array(actions),
        "errors": errors_arr,
        "ended_early": ended_early,
    }
