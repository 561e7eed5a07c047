"""Shipped-agent format: export from SB3, weights-only load, identical actions, shipped files."""

import json

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

import agents  # noqa: E402
from agents.algos import algorithm  # noqa: E402
from agents.envs import make_sb3_env  # noqa: E402
from agents.shipped import (  # noqa: E402
    PRETRAINED_DIR,
    available,
    export_policy,
    load_pretrained,
    policy_from_sb3,
)


def _model(algo):
    env = VecNormalize(make_sb3_env("SphereRoll-v1", "mixed", 3, control_dt=0.1), gamma=0.98)
    kwargs = {"policy_kwargs": {"net_arch": [32, 16]}, "seed": 0, "device": "cpu"}
    if algo in ("sac", "tqc"):
        kwargs["learning_starts"] = 1000
    model = algorithm(algo)("MlpPolicy", env, **kwargs)
    env.reset()
    for _ in range(40):  # non-trivial normalization statistics
        env.step(np.random.default_rng(0).uniform(-1, 1, (3, 2)).astype(np.float32))
    with torch.no_grad():  # weights away from their initialization
        for p in model.policy.parameters():
            p.add_(0.3 * torch.randn_like(p))
    return model, env


@pytest.mark.parametrize("algo", ["ppo", "sac", "tqc"])
def test_round_trip_gives_identical_actions(tmp_path, algo):
    if algo == "tqc":
        pytest.importorskip("sb3_contrib")
    model, vecnorm = _model(algo)
    policy = policy_from_sb3(
        model, vecnorm, env_id="SphereRoll-v1", control_dt=0.1, training={"seed": 0}
    )
    path = export_policy(policy, tmp_path)
    assert path.name == f"{algo}_SphereRoll-v1_dt0.1.pt"
    torch.load(path, weights_only=True)  # plain tensors only
    loaded = load_pretrained(algo, "SphereRoll-v1", 0.1, directory=tmp_path)
    assert loaded.metadata["training"] == {"seed": 0}
    obs = np.random.default_rng(1).normal(0, 0.5, (64, 14)).astype(np.float32)
    expected, _ = model.predict(vecnorm.normalize_obs(obs), deterministic=True)
    actions, state = loaded.predict(obs)
    assert state is None
    np.testing.assert_allclose(actions, expected, rtol=0, atol=1e-6)
    assert np.abs(actions).max() > 0.5  # a real policy, not zeros
    single, _ = loaded.predict(obs[5])
    np.testing.assert_allclose(single, expected[5], atol=1e-6)


@pytest.mark.parametrize("algo", ["sbx_sac", "sbx_tqc"])
def test_sbx_round_trip_gives_sbx_actions(tmp_path, algo):
    """An SBX actor exported as torch acts as SBX's own flax network does."""
    pytest.importorskip("sbx")
    import jax

    env = make_sb3_env("SphereRoll-v0", "mixed", 3, control_dt=0.1)
    model = algorithm(algo)(
        "MlpPolicy",
        env,
        seed=0,
        learning_starts=1000,
        policy_kwargs={"net_arch": [32, 16], "activation_fn": jax.nn.elu},
    )
    key = jax.random.PRNGKey(1)  # weights away from their initialization
    state = model.policy.actor_state
    leaves, tree = jax.tree_util.tree_flatten(state.params)
    keys = jax.random.split(key, len(leaves))
    noisy = [w + 0.3 * jax.random.normal(k, w.shape) for w, k in zip(leaves, keys, strict=True)]
    model.policy.actor_state = state.replace(params=jax.tree_util.tree_unflatten(tree, noisy))
    policy = policy_from_sb3(model, env_id="SphereRoll-v0", control_dt=0.1, action_scale=0.4)
    path = export_policy(policy, tmp_path)
    assert path.name == f"{algo}_SphereRoll-v0_dt0.1.pt"
    torch.load(path, weights_only=True)
    loaded = load_pretrained(algo, "SphereRoll-v0", 0.1, directory=tmp_path)
    assert loaded.metadata["hidden"] == [32, 16] and loaded.metadata["activation"] == "elu"
    obs = np.random.default_rng(2).normal(0, 0.5, (64, 14)).astype(np.float32)
    expected, _ = model.predict(obs, deterministic=True)
    actions, _ = loaded.predict(obs)
    np.testing.assert_allclose(actions, 0.4 * expected, rtol=0, atol=1e-6)
    assert np.abs(expected).max() > 0.5  # a real policy, not zeros


def test_unknown_combination_lists_available(tmp_path):
    model, vecnorm = _model("ppo")
    export_policy(
        policy_from_sb3(model, vecnorm, env_id="SphereRoll-v0", control_dt=0.15), tmp_path
    )
    assert available(tmp_path) == [("ppo", "SphereRoll-v0", 0.15)]
    with pytest.raises(ValueError, match=r"\('ppo', 'SphereRoll-v0', 0.15\)"):
        load_pretrained("sac", "SphereRoll-v0", 0.15, directory=tmp_path)
    with pytest.raises(ValueError, match="must be one of the shipped agents"):
        load_pretrained("ppo", "SphereRoll-v1", 0.15, directory=tmp_path)


def test_predict_checks_input(tmp_path):
    model, vecnorm = _model("sac")
    policy = policy_from_sb3(model, vecnorm, env_id="SphereRoll-v1", control_dt=0.1)
    with pytest.raises(ValueError, match="observation must have shape"):
        policy.predict(np.zeros(13))
    with pytest.raises(ValueError, match="deterministic"):
        policy.predict(np.zeros(14), deterministic=False)


SHIPPED = available()


@pytest.mark.skipif(not SHIPPED, reason="no shipped agents yet")
@pytest.mark.parametrize("key", SHIPPED, ids=lambda k: f"{k[0]}-{k[1]}-{k[2]:g}")
def test_shipped_agents_load_small_and_documented(key):
    algo, env_id, dt = key
    policy = agents.load_pretrained(algo, env_id, dt)
    stem = f"{algo}_{env_id}_dt{dt:g}"
    assert (PRETRAINED_DIR / f"{stem}.pt").stat().st_size <= 2 * 2**20
    meta = json.loads((PRETRAINED_DIR / f"{stem}.json").read_text())
    training = meta["training"]
    for field in ("command", "seed", "timesteps", "wall_time_s"):
        assert training[field] is not None, field
    # a batch of observations gets the actions of the observations one by one
    env = gym.make(env_id, task="circle", control_dt=dt)
    obs, _ = env.reset(seed=0)
    seen = []
    for _ in range(5):
        action, _ = policy.predict(obs)
        seen.append(obs)
        obs, *_ = env.step(action)
    batch, _ = policy.predict(np.array(seen))
    np.testing.assert_allclose(batch, [policy.predict(o)[0] for o in seen], rtol=0, atol=1e-6)


def test_index_shows_run_folders_not_machine_paths(tmp_path):
    """The index written from an agent's metadata shows absolute output folders as runs/<name>
    and leaves relative paths and units alone."""
    from agents.shipped import write_index

    model, vecnorm = _model("ppo")
    command = (
        "python -m agents.train --out /home/someone/exp/run_s0 --export /tmp/export "
        "--init-from agents/pretrained/ppo_SphereRoll-v1_dt0.1.pt"
    )
    training = {
        "command": command,
        "seed": 0,
        "timesteps": 1,
        "wall_time_s": 1.0,
        "note": "speed 0.3 m/s; stage 1 in /home/someone/exp/stage1",
    }
    policy = policy_from_sb3(
        model, vecnorm, env_id="SphereRoll-v1", control_dt=0.1, training=training
    )
    export_policy(policy, tmp_path)
    index = write_index(tmp_path).read_text()
    assert "/home/someone" not in index and "/tmp/export" not in index
    assert "--out runs/run_s0 --export runs/export" in index
    assert "--init-from agents/pretrained/ppo_SphereRoll-v1_dt0.1.pt" in index
    assert "speed 0.3 m/s; stage 1 in runs/stage1" in index
