"""The Gymnasium-VectorEnv -> SB3-VecEnv adapter and the mixed-task vector env."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")

from stable_baselines3.common.vec_env import DummyVecEnv  # noqa: E402

import sphere_env  # noqa: E402, F401
from agents.envs import MixedTaskVectorEnv, make_sb3_env, make_vector_env  # noqa: E402
from agents.vec_adapter import GymnasiumVecEnvAdapter, split_infos  # noqa: E402

KW = {"control_dt": 0.1, "episode_time": 1.0}  # 10 steps per episode: several resets


def _run_both(vec, dummy, steps, seed):
    """Step both VecEnvs with the same random actions; collect what they return."""
    rng = np.random.default_rng(seed)
    vec.seed(seed)
    dummy.seed(seed)
    out_v, out_d = [vec.reset()], [dummy.reset()]
    for _ in range(steps):
        actions = rng.uniform(-1, 1, (vec.num_envs, 2)).astype(np.float32)
        vec.step_async(actions)
        dummy.step_async(actions)
        out_v.append(vec.step_wait())
        out_d.append(dummy.step_wait())
    return out_v, out_d


def _compare(out_v, out_d):
    np.testing.assert_allclose(out_v[0], out_d[0], rtol=0, atol=1e-6)
    n_done = 0
    for (ov, rv, dv, iv), (od, rd, dd, idd) in zip(out_v[1:], out_d[1:], strict=True):
        np.testing.assert_allclose(ov, od, rtol=0, atol=1e-6)
        np.testing.assert_allclose(rv, rd, rtol=1e-6, atol=1e-9)
        np.testing.assert_array_equal(dv, dd)
        for a, b in zip(iv, idd, strict=True):
            assert a["TimeLimit.truncated"] == b["TimeLimit.truncated"]
            assert ("terminal_observation" in a) == ("terminal_observation" in b)
            if "terminal_observation" in a:
                np.testing.assert_allclose(
                    a["terminal_observation"], b["terminal_observation"], atol=1e-6
                )
            np.testing.assert_allclose(a["position"], b["position"], atol=1e-9)
            assert a["tracking_error"] == pytest.approx(b["tracking_error"], abs=1e-9)
        n_done += int(dv.sum())
    return n_done


@pytest.mark.parametrize("task", ["step", "circle"])
def test_adapter_matches_dummy_vec_env(task):
    n = 3
    vec = GymnasiumVecEnvAdapter(gym.make_vec("SphereRoll-v1", num_envs=n, task=task, **KW))
    dummy = DummyVecEnv([lambda: gym.make("SphereRoll-v1", task=task, **KW)] * n)
    out_v, out_d = _run_both(vec, dummy, steps=35, seed=7)
    assert _compare(out_v, out_d) == 3 * n  # three episode ends per sub-env, all compared


def test_adapter_partial_resets_with_reset_mask():
    """Sub-envs of different episode lengths finish at different steps (Gymnasium reset_mask)."""
    times = [0.5, 1.0, 0.7]

    def single(t):
        return lambda: gym.make("SphereRoll-v1", task="line", control_dt=0.1, episode_time=t)

    sync = gym.vector.SyncVectorEnv([single(t) for t in times])
    vec = GymnasiumVecEnvAdapter(sync)
    dummy = DummyVecEnv([single(t) for t in times])
    out_v, out_d = _run_both(vec, dummy, steps=30, seed=3)
    assert _compare(out_v, out_d) == 30 // 5 + 30 // 10 + 30 // 7


def test_adapter_rejects_same_step_autoreset():
    venv = gym.make_vec(
        "SphereRoll-v1",
        num_envs=2,
        vectorization_mode="sync",
        vector_kwargs={"autoreset_mode": gym.vector.AutoresetMode.SAME_STEP},
    )
    with pytest.raises(ValueError, match="autoreset_mode"):
        GymnasiumVecEnvAdapter(venv)


def test_split_infos_respects_masks():
    info = {"a": np.array([1, 2]), "_a": np.array([True, False]), "b": np.array([3.0, 4.0])}
    assert split_infos(info, 2) == [{"a": 1, "b": 3.0}, {"b": 4.0}]


def test_mixed_task_env_groups_match_single_envs():
    """Sub-env i of the mixed env runs its group's task and matches a single env seeded s + i."""
    mixed = MixedTaskVectorEnv("SphereRoll-v1", 5, **KW)
    assert list(mixed.task_of_env) == ["step", "step", "line", "line", "circle"]
    obs, _ = mixed.reset(seed=11)
    singles = [gym.make("SphereRoll-v1", task=t, **KW) for t in mixed.task_of_env]
    ref = np.stack([e.reset(seed=11 + i)[0] for i, e in enumerate(singles)])
    np.testing.assert_allclose(obs, ref, atol=1e-6)
    rng = np.random.default_rng(0)
    for _ in range(12):
        act = rng.uniform(-1, 1, (5, 2))
        obs, rew, term, trunc, info = mixed.step(act)
        for i, env in enumerate(singles):
            o, r, te, tr, _ = env.step(act[i])
            np.testing.assert_allclose(obs[i], o, atol=1e-6)
            assert rew[i] == pytest.approx(r)
            assert trunc[i] == tr
        if trunc.any():
            break
    assert trunc.all()  # all 10-step episodes end together


def test_mixed_task_env_through_adapter_resets_and_rejects_bad_args():
    env = make_sb3_env("SphereRoll-v0", "mixed", 3, monitor=False, **KW)
    env.seed(0)
    env.reset()
    dones = []
    for _ in range(10):
        env.step_async(np.zeros((3, 2), np.float32))
        _, _, done, infos = env.step_wait()
        dones.append(done)
    assert np.all(dones[-1]) and not np.any(dones[:-1])
    assert all("terminal_observation" in i for i in infos)
    with pytest.raises(ValueError, match="num_envs"):
        MixedTaskVectorEnv("SphereRoll-v1", 2)
    with pytest.raises(ValueError, match="task"):
        make_vector_env("SphereRoll-v1", "spiral", 3)
