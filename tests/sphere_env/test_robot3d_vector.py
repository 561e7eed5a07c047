"""The threaded SphereRoll3D vector env against single envs, and its partial resets."""

import gymnasium as gym
import numpy as np
import pytest

import sphere_env  # noqa: F401

pytest.importorskip("mujoco")

KW = {"control_dt": 0.05, "physics_dt": 0.005, "episode_time": 0.3}


def _actions(n, steps, seed=0):
    return np.random.default_rng(seed).uniform(-0.5, 0.5, (steps, n, 2)).astype(np.float32)


@pytest.mark.parametrize("env_id", ["SphereRoll3D-v0", "SphereRoll3D-v1"])
def test_vector_matches_single_envs_through_autoreset(env_id):
    """Sub-env i is the single env seeded s + i, step for step, across an autoreset."""
    n, steps = 4, 9  # episodes of 6 steps: one autoreset step, then a second episode
    venv = gym.make_vec(env_id, num_envs=n, threads=2, task="step", **KW)
    singles = [gym.make(env_id, task="step", **KW) for _ in range(n)]
    obs, info = venv.reset(seed=7)
    single_obs = [env.reset(seed=7 + i)[0] for i, env in enumerate(singles)]
    np.testing.assert_array_equal(obs, np.array(single_obs))
    actions = _actions(n, steps)
    pending = [False] * n
    for k in range(steps):
        obs, rew, term, trunc, info = venv.step(actions[k])
        for i, env in enumerate(singles):
            if pending[i]:  # NEXT_STEP autoreset: this step resets and ignores the action
                expected, _ = env.reset()
                assert rew[i] == 0.0 and not term[i] and not trunc[i]
                pending[i] = False
            else:
                expected, r, te, tr, inf = env.step(actions[k, i])
                assert rew[i] == r and term[i] == te and trunc[i] == tr
                np.testing.assert_array_equal(info["position"][i], inf["position"])
                pending[i] = te or tr
            np.testing.assert_array_equal(obs[i], expected)
    assert venv.threads == 2
    venv.close()


def test_partial_reset_and_bad_input():
    n = 3
    venv = gym.make_vec("SphereRoll3D-v1", num_envs=n, task="line", **KW)
    venv.reset(seed=0)
    for a in _actions(n, 2):
        obs, *_ = venv.step(a)
    mask = np.array([False, True, False])
    fresh, info = venv.reset(seed=[None, 5, None], options={"reset_mask": mask})
    single = gym.make("SphereRoll3D-v1", task="line", **KW)
    np.testing.assert_array_equal(fresh[1], single.reset(seed=5)[0])
    np.testing.assert_array_equal(fresh[~mask], obs[~mask])  # the others keep their state
    with pytest.raises(ValueError, match="actions must have shape"):
        venv.step(np.zeros((2, 2)))
    with pytest.raises(ValueError, match="actions must be finite"):
        venv.step(np.full((n, 2), np.nan))
    with pytest.raises(ValueError, match="threads"):
        gym.make_vec("SphereRoll3D-v1", num_envs=2, threads=3)
    with pytest.raises(ValueError, match="render_mode"):
        gym.make_vec("SphereRoll3D-v1", num_envs=2, render_mode="rgb_array")


def test_mixed_tasks_partial_reset_inside_a_group():
    """Training's mixed-task env resets single sub-envs of a group (3D episodes can end early)."""
    from agents.envs import MixedTaskVectorEnv

    venv = MixedTaskVectorEnv("SphereRoll3D-v1", 6, **KW)
    obs, _ = venv.reset(seed=3)
    for a in _actions(6, 2):
        obs, *_ = venv.step(a)
    mask = np.array([True, False, False, False, False, True])
    fresh, _ = venv.reset(seed=[11, 0, 0, 0, 0, 16], options={"reset_mask": mask})
    for i, task in ((0, "step"), (5, "circle")):
        single = gym.make("SphereRoll3D-v1", task=task, **KW)
        np.testing.assert_array_equal(fresh[i], single.reset(seed=11 if i == 0 else 16)[0])


def test_training_physics_dt_against_rk4_at_1_ms():
    """The 3D agent trains at physics_dt 5 ms: the LQR's paper-circle torques replayed open loop
    there stay within 0.1 mm of RK4 at 1 ms over the 20 s (0.024 mm measured)."""
    from baselines import LQR
    from sphere_env.trajectories import PAPER_CIRCLE

    def run(physics_dt, actions=None):
        env = gym.make("SphereRoll3D-v1", task=PAPER_CIRCLE, control_dt=0.1, physics_dt=physics_dt)
        obs, info = env.reset(seed=0)
        policy, taken, path = LQR(0.1), [], [info["position"]]
        for k in range(env.unwrapped.max_steps):
            action = policy.predict(obs)[0] if actions is None else actions[k]
            taken.append(action)
            obs, *_, info = env.step(action)
            path.append(info["position"])
        return np.array(path), taken

    reference, actions = run(0.001)
    coarse, _ = run(0.005, actions)
    assert np.abs(coarse - reference).max() < 1e-4
    assert np.abs(reference[-1]).max() > 0.5  # it did go round the circle


def test_state_beyond_physical_bounds_ends_the_episode():
    """As in the decoupled envs, a centre beyond 1e3 m ends the episode, the state kept."""
    env = gym.make("SphereRoll3D-v1", task="step", control_dt=0.05)
    far = np.zeros(8)
    far[0] = far[1] = 1.0e3 / 0.2 * 1.01  # theta: y = R theta just past 1e3 m
    obs, info = env.reset(seed=0, options={"initial_state": far})
    qpos = info["qpos"].copy()
    obs, reward, terminated, truncated, info = env.step(np.zeros(2, dtype=np.float32))
    assert terminated and info["nonfinite"]
    np.testing.assert_array_equal(info["qpos"], qpos)
    assert np.all(np.isfinite(obs)) and np.isfinite(reward)
