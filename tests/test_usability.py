"""What a new user runs into: rendering without sound hardware, case of algorithm names."""

from __future__ import annotations

import numpy as np
import pytest

import sphere_env


def test_rgb_array_rendering_does_not_start_the_mixer(monkeypatch):
    pygame = pytest.importorskip("pygame")
    pygame.quit()  # a clean slate: whatever earlier tests started
    # SDL's dummy audio driver always opens, so a pygame.init() would start the mixer here
    monkeypatch.setenv("SDL_AUDIODRIVER", "dummy")
    env = sphere_env.SphereRollEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(2))
    frame = env.render()
    assert frame.ndim == 3 and frame.std() > 0.0
    assert pygame.mixer.get_init() is None  # no audio device opened, so no ALSA noise
    env.close()


def test_load_pretrained_ignores_the_case_of_algo():
    agents = pytest.importorskip("agents")
    lower = agents.load_pretrained("ppo", "SphereRoll-v1", 0.1)
    upper = agents.load_pretrained("PPO", "SphereRoll-v1", 0.1)
    obs = np.linspace(-0.5, 0.5, 14).astype(np.float32)
    np.testing.assert_array_equal(lower.predict(obs)[0], upper.predict(obs)[0])
    with pytest.raises(ValueError, match="shipped agents"):
        agents.load_pretrained("td3", "SphereRoll-v1", 0.1)


def test_action_scale_reaches_env_and_exported_policy():
    pytest.importorskip("stable_baselines3")
    import torch

    from agents.envs import VecActionScale
    from agents.hyperparameters import action_curve, action_metadata, action_scale
    from agents.shipped import PretrainedPolicy, build_actor

    class Recorder:  # the smallest VecEnv stand-in: remembers what it was asked to do
        num_envs, observation_space, action_space = 1, None, None
        render_mode = None

        def step_async(self, actions):
            self.actions = actions

    inner = Recorder()
    wrapper = VecActionScale.__new__(VecActionScale)
    wrapper.venv, wrapper.scale, wrapper.curve = inner, 0.4, "linear"
    wrapper.step_async(np.array([[1.0, -0.5]]))
    np.testing.assert_allclose(inner.actions, [[0.4, -0.2]])
    # the cubic curve: slope 0.4 at zero, the full torque at |a| = 1
    wrapper.curve = "cubic"
    wrapper.step_async(np.array([[1.0, -0.5, 0.0]]))
    np.testing.assert_allclose(inner.actions, [[1.0, -0.2 - 0.6 * 0.125, 0.0]])
    for bad in (0.0, 1.5, "x"):
        with pytest.raises(ValueError, match="action_scale"):
            action_scale({"action_scale": bad})
    for bad in ("cubed", 3, None):
        with pytest.raises(ValueError, match="action_curve"):
            action_curve({"action_curve": bad})
    assert action_metadata({"action_scale": 0.4, "action_curve": "cubic"}) == {
        "action_scale": 0.4,
        "action_curve": "cubic",
    }
    assert action_metadata({"action_curve": "cubic"}) == {}  # at scale 1 the identity

    torch.manual_seed(0)
    actor = build_actor(14, [8], 2, "relu")
    meta = {
        "algo": "sac",
        "env_id": "SphereRoll-v1",
        "control_dt": 0.1,
        "squash": "tanh",
        "obs_dim": 14,
        "obs_norm": None,
    }
    plain = PretrainedPolicy(actor, meta)
    scaled = PretrainedPolicy(actor, {**meta, "action_scale": 0.4})
    obs = np.linspace(-1, 1, 28).reshape(2, 14).astype(np.float32)
    np.testing.assert_allclose(scaled.predict(obs)[0], 0.4 * plain.predict(obs)[0], rtol=1e-6)
    cubic = PretrainedPolicy(actor, {**meta, "action_scale": 0.4, "action_curve": "cubic"})
    u = plain.predict(obs)[0]
    np.testing.assert_allclose(cubic.predict(obs)[0], 0.4 * u + 0.6 * u**3, rtol=1e-6)
    with pytest.raises(ValueError, match="action_curve"):
        PretrainedPolicy(actor, {**meta, "action_curve": "square"})


def test_the_id_fixes_the_model():
    import gymnasium as gym

    with pytest.raises(ValueError, match="use SphereRoll-v0 for model='paper'"):
        gym.make("SphereRoll-v1", model="paper")
    with pytest.raises(ValueError, match="model is set by the id"):
        gym.make_vec("SphereRoll-v0", num_envs=2, model="rolling")
    assert gym.make("SphereRoll-v1", model="rolling").unwrapped.model == "rolling"
    assert gym.make_vec("SphereRoll-v0", num_envs=2).model == "paper"


def test_a_policy_made_for_another_control_period_is_refused():
    import gymnasium as gym

    from agents import load_pretrained
    from baselines import LQR, rollout

    env = gym.make("SphereRoll-v1", control_dt=0.15)
    with pytest.raises(ValueError, match=r"policy control_dt \(0.1 s\) must be the env's"):
        rollout(env, LQR(0.1))
    with pytest.raises(ValueError, match="another control period"):
        rollout(env, load_pretrained("ppo", "SphereRoll-v1", 0.1))
    fine = gym.make("SphereRoll-v1", control_dt=0.01)
    assert rollout(fine, LQR(0.1), hold=10, max_steps=20)["dt"] == 0.01  # sample and hold
