"""The native vector env against single envs, step for step, through autoresets."""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.vector import AutoresetMode

import sphere_env  # noqa: F401
from sphere_env import SphereRollEnv
from sphere_env.trajectories import Line
from sphere_env.vector import SphereRollVectorEnv


def _run_single(env_id, seed, actions, episode_time, task, **kwargs):
    """What a single env produces, with the vector env's NEXT_STEP autoreset convention."""
    env = gym.make(env_id, task=task, episode_time=episode_time, **kwargs)
    obs, _ = env.reset(seed=seed)
    out_obs, out_rew, out_done = [obs], [], []
    needs_reset = False
    for action in actions:
        if needs_reset:
            obs, _ = env.reset()
            reward, terminated, truncated = 0.0, False, False
        else:
            obs, reward, terminated, truncated, _ = env.step(action)
        needs_reset = terminated or truncated
        out_obs.append(obs)
        out_rew.append(reward)
        out_done.append(terminated or truncated)
    return np.array(out_obs), np.array(out_rew), np.array(out_done)


@pytest.mark.parametrize("env_id", ["SphereRoll-v0", "SphereRoll-v1"])
@pytest.mark.parametrize("parallel", [False, True])
@pytest.mark.parametrize("noise", [0.0, 0.02])
def test_vector_matches_single_through_autoreset(env_id, parallel, noise):
    n, steps, seed = 3, 16, 11
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1.2, 1.2, (steps, n, 2))
    kwargs = {"observation_noise": noise}
    if parallel:  # the threaded kernel, forced even for 3 envs
        model = "paper" if env_id.endswith("v0") else "rolling"
        venv = SphereRollVectorEnv(
            num_envs=n, task="circle", episode_time=0.05, model=model, parallel=True, **kwargs
        )
    else:
        venv = gym.make_vec(env_id, num_envs=n, task="circle", episode_time=0.05, **kwargs)
    obs, _ = venv.reset(seed=seed)
    v_obs, v_rew, v_done = [obs], [], []
    for a in actions:
        obs, reward, terminated, truncated, _ = venv.step(a)
        v_obs.append(obs)
        v_rew.append(reward)
        v_done.append(terminated | truncated)
    v_obs, v_rew, v_done = np.array(v_obs), np.array(v_rew), np.array(v_done)
    assert v_done.any()  # the run went through episode ends
    for i in range(n):
        s_obs, s_rew, s_done = _run_single(
            env_id, seed + i, actions[:, i], 0.05, "circle", **kwargs
        )
        np.testing.assert_array_equal(v_obs[:, i], s_obs)
        np.testing.assert_array_equal(v_rew[:, i], s_rew)
        np.testing.assert_array_equal(v_done[:, i], s_done)


def test_make_vec_gives_native_env_with_metadata():
    venv = gym.make_vec("SphereRoll-v1", num_envs=4, control_dt=0.1)
    assert isinstance(venv.unwrapped, SphereRollVectorEnv)
    assert venv.metadata["autoreset_mode"] is AutoresetMode.NEXT_STEP
    assert venv.unwrapped.model == "rolling"
    obs, info = venv.reset(seed=[1, 2, 3, 4])
    assert obs.shape == (4, 14) and obs.dtype == np.float32
    assert venv.observation_space.contains(obs)
    single = SphereRollEnv(model="rolling", control_dt=0.1)
    np.testing.assert_array_equal(obs[2], single.reset(seed=3)[0])
    for key in ("time", "q", "qd", "position", "reference", "tracking_error", "torque"):
        assert len(info[key]) == 4 and info[f"_{key}"].all()


def test_vector_infos_and_bad_actions():
    venv = SphereRollVectorEnv(num_envs=2, task=Line((0.1, 0.0)), model="rolling")
    venv.reset(seed=0)
    before = venv.states
    for bad in (np.zeros((2, 3)), np.array([[0.0, 0.0], [np.nan, 0.0]]), np.zeros(2)):
        with pytest.raises(ValueError, match="actions"):
            venv.step(bad)
    np.testing.assert_array_equal(venv.states, before)
    _, rewards, _, _, info = venv.step(np.array([[3.0, 0.0], [0.0, -0.5]]))
    np.testing.assert_array_equal(info["torque"], [[2.5, 0.0], [0.0, -1.25]])
    np.testing.assert_allclose(info["time"], 0.01)
    assert rewards.shape == (2,)


def test_vector_custom_callable_paths():
    def slow_arc(t):
        return (
            np.array([math.sin(0.1 * t), 0.0]),
            np.array([0.1 * math.cos(0.1 * t), 0.0]),
            np.array([-0.01 * math.sin(0.1 * t), 0.0]),
        )

    venv = SphereRollVectorEnv(num_envs=2, task=slow_arc)
    single = SphereRollEnv(task=slow_arc)
    obs_v, _ = venv.reset(seed=5)
    obs_s, _ = single.reset(seed=6)
    np.testing.assert_array_equal(obs_v[1], obs_s)
    for _ in range(3):
        obs_v, *_ = venv.step(np.full((2, 2), 0.3))
        obs_s, *_ = single.step(np.full(2, 0.3))
    np.testing.assert_array_equal(obs_v[1], obs_s)


@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"num_envs": 0}, "num_envs"),
        ({"task": "zigzag"}, "task"),
        ({"control_dt": 0.0123}, "whole multiple"),
        ({"render_mode": "human"}, "render_mode"),
    ],
)
def test_vector_bad_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SphereRollVectorEnv(**kwargs)


def test_vector_reset_options_and_seed_list_length():
    venv = SphereRollVectorEnv(num_envs=2)
    with pytest.raises(ValueError, match="seed"):
        venv.reset(seed=[1, 2, 3])
    with pytest.raises(ValueError, match="initial_state"):
        venv.reset(options={"initial_state": np.zeros((3, 8))})
    _, info = venv.reset(options={"initial_state": np.arange(8.0) / 10})
    np.testing.assert_array_equal(info["q"][1], np.arange(4.0) / 10)


def test_render_rgb_array_top_view():
    pytest.importorskip("pygame")
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        env = gym.make("SphereRoll-v1", task="circle", render_mode="rgb_array", control_dt=0.1)
    env.reset(seed=0)
    first = env.render()
    for _ in range(20):
        env.step(np.array([0.5, 0.2]))
    frame = env.render()
    assert frame.dtype == np.uint8 and frame.ndim == 3 and frame.shape[2] == 3
    assert not np.array_equal(first, frame)  # the picture follows the motion
    # the reference (orange) and the sphere (blue) are both drawn
    assert np.any((frame[..., 0] > 200) & (frame[..., 2] < 80))
    assert np.any((frame[..., 2] > 180) & (frame[..., 0] < 80))
    env.close()


def test_render_human_mode_runs_headless():
    pytest.importorskip("pygame")
    env = SphereRollEnv(render_mode="human", control_dt=0.1)
    env.reset(seed=0)
    for _ in range(3):
        env.step(np.zeros(2))
    assert env.render() is None
    env.close()


def test_partial_reset_with_mask_matches_single_env():
    venv = SphereRollVectorEnv(num_envs=3, task="line", observation_noise=0.01)
    obs0, _ = venv.reset(seed=20)
    obs1, *_ = venv.step(np.full((3, 2), 0.4))
    states = venv.states
    mask = np.array([False, True, False])
    obs2, info = venv.reset(seed=40, options={"reset_mask": mask})
    np.testing.assert_array_equal(obs2[[0, 2]], obs1[[0, 2]])  # untouched envs: same obs
    np.testing.assert_array_equal(venv.states[[0, 2]], states[[0, 2]])
    single = SphereRollEnv(task="line", observation_noise=0.01)
    np.testing.assert_array_equal(obs2[1], single.reset(seed=41)[0])  # seed + i, as ever
    assert info["time"].tolist() == [0.01, 0.0, 0.01]
    with pytest.raises(ValueError, match="reset_mask"):
        venv.reset(options={"reset_mask": np.ones(2, dtype=bool)})


def test_the_top_view_holds_still_over_an_episode_with_scale_bar_and_legend():
    pytest.importorskip("pygame")
    from baselines import LQR
    from sphere_env.rendering import SIZE

    env = gym.make("SphereRoll-v1", task="line", render_mode="rgb_array", control_dt=0.1)
    obs, _ = env.reset(seed=3)
    renderer_views, policy = [], LQR(0.1)
    for _ in range(40):
        env.render()
        view = env.unwrapped._renderer.view
        renderer_views.append((tuple(view[0]), view[1]))
        obs, *_ = env.step(policy.predict(obs)[0])
    assert len(set(renderer_views)) == 1  # no re-zoom while the robot tracks the line
    center, span = env.unwrapped._renderer.view
    end = env.unwrapped.trajectory(env.unwrapped.episode_time)[0]  # the line's far end in view
    assert np.all(np.abs(end - center) <= span / 2)
    metres, px = env.unwrapped._renderer.scale_bar
    assert px == round(metres * (SIZE - 80) / span) and 0 < px <= (SIZE - 80) / 4
    # a new episode fits its own path
    env.reset(seed=4)
    env.render()
    assert env.unwrapped._renderer.view[1] != span
    # the robot far off the path widens the view instead of leaving it
    env.reset(seed=3, options={"initial_state": [0, 0, -50.0, -50.0, 0, 0, 0, 0]})
    frame = env.render()
    center, span = env.unwrapped._renderer.view
    assert np.all(np.abs(np.array([10.0, 0.0]) - center) <= span / 2)  # x = -R phi = 10 m
    assert frame.shape == (SIZE, SIZE, 3)
    env.close()
