"""The MuJoCo sampling tracker against the env it drives and against the 3D follower."""

import gymnasium as gym
import numpy as np
import pytest

import sphere_env  # noqa: F401  (registers the ids)
from baselines import PathFollower3D
from baselines.mujoco_optimum import mujoco_sampling_tracking


@pytest.mark.parametrize(
    ("kwargs", "name"),
    [
        ({"samples": 4}, "samples"),
        ({"iterations": 0}, "iterations"),
        ({"horizon": 0.0}, "horizon"),
        ({"max_tilt": 2.0}, "max_tilt"),
        ({"tilt_weight": -1.0}, "tilt_weight"),
        ({"plan_physics_dt": 0.003}, "plan_physics_dt"),
        ({"plan_physics_dt": 0.2}, "plan_physics_dt"),
        ({"seed": -1}, "seed"),
    ],
)
def test_bad_input_raises_naming_the_parameter(kwargs, name):
    args = {"task": "circle", "seed": 0, "control_dt": 0.1, **kwargs}
    with pytest.raises(ValueError, match=name):
        mujoco_sampling_tracking(**args)


def _replay(task, seed, control_dt, actions, episode_time):
    """The env's own errors and tilts under ``actions`` applied open loop."""
    env = gym.make("SphereRoll3D-v1", task=task, control_dt=control_dt, episode_time=episode_time)
    _, info = env.reset(seed=seed)
    errors, tilts = [info["tracking_error"]], [abs(info["axle_tilt"])]
    for action in actions:
        _, _, _, _, info = env.step(action)
        errors.append(info["tracking_error"])
        tilts.append(abs(info["axle_tilt"]))
    return np.array(errors), max(tilts)


def test_the_reported_episode_is_the_env_s_own():
    """The figures describe a real MuJoCo trajectory under the torque bound: its actions,
    replayed open loop on a fresh env, give the same errors and the same largest tilt."""
    result = mujoco_sampling_tracking(
        "line", 2, 0.1, episode_time=2.0, samples=8, iterations=1, settle_time=1.0
    )
    assert result["actions"].shape == (20, 2) and result["actions"].dtype == np.float32
    assert np.abs(result["actions"]).max() <= 1.0
    errors, tilt = _replay("line", 2, 0.1, result["actions"], 2.0)
    np.testing.assert_array_equal(errors, result["errors"])
    assert tilt == result["max_tilt_rad"]
    late = errors[np.arange(len(errors)) * 0.1 >= 1.0]
    assert result["rms_after_settle_m"] == pytest.approx(np.sqrt(np.mean(late**2)), rel=1e-12)


@pytest.mark.slow
def test_it_reaches_a_circle_that_starts_along_the_axle_where_the_follower_does_not():
    """Random circle 3 at 0.1 s starts 72 deg off the rolling direction. Over its first 8 s
    the follower is still 10 cm off after 3 s; the tracker, which knows the path and plans on
    MuJoCo, comes within 6 cm, the axle under 45 deg."""
    dt, episode_time = 0.1, 8.0
    result = mujoco_sampling_tracking("circle", 3, dt, episode_time=episode_time)
    env = gym.make("SphereRoll3D-v1", task="circle", control_dt=dt, episode_time=episode_time)
    record = sphere_env.rollout.rollout(env, PathFollower3D(dt), seed=3)
    error = np.linalg.norm(record["position"] - record["reference"], axis=1)
    follower = np.sqrt(np.mean(error[np.arange(len(error)) * dt >= 3.0] ** 2))
    assert follower > 0.1
    assert result["rms_after_settle_m"] < 0.06
    assert np.degrees(result["max_tilt_rad"]) < 45.0
