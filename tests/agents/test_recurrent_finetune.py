"""An LSTM student fine-tuned with sb3-contrib's RecurrentPPO: it starts as the student, its
export acts as RecurrentPPO's own predict does, and its actor trains after the warm-up."""

import pickle

import gymnasium as gym
import numpy as np
import pytest
import torch

pytest.importorskip("sb3_contrib")

from sb3_contrib import RecurrentPPO  # noqa: E402

import sphere_env  # noqa: E402, F401
from agents import train as tr  # noqa: E402
from agents.recurrent import RecurrentActor, RecurrentPolicy  # noqa: E402
from agents.shipped import export_policy, load_policy, policy_from_sb3  # noqa: E402

ENTRY = """\
SphereRoll-v1:
  n_envs: 3
  policy: MlpLstmPolicy
  normalize: {norm_obs: true, norm_reward: true, clip_obs: 10.0}
  gamma_horizon: 4.0
  n_steps: 32
  batch_size: 32
  n_epochs: 2
  learning_rate: 1.0e-3
  policy_kwargs:
    net_arch: {pi: [16], vf: [16]}
    activation_fn: tanh
    log_std_init: -2.0
    lstm_hidden_size: 8
    n_lstm_layers: 1
"""


def student(tmp_path):
    """A random LSTM actor of SphereRoll-v1 with observation statistics, written as a file."""
    env = gym.make("SphereRoll-v1", task="circle", control_dt=0.1)
    obs = np.array([env.reset(seed=s)[0] for s in range(20)])
    torch.manual_seed(0)
    actor = RecurrentActor(14, 8, [16], 2, "tanh")
    meta = {
        "format": 1,
        "algo": "recurrent_ppo",
        "env_id": "SphereRoll-v1",
        "control_dt": 0.1,
        "obs_dim": 14,
        "act_dim": 2,
        "hidden": [16],
        "activation": "tanh",
        "squash": "clip",
        "lstm_hidden": 8,
        "obs_norm": {
            "mean": obs.mean(0).tolist(),
            "var": (obs.var(0) + 0.1).tolist(),
            "epsilon": 1e-8,
            "clip_obs": 10.0,
        },
    }
    return export_policy(RecurrentPolicy(actor, meta), tmp_path / "student")


def episode_observations(policy, seed=0, steps=25):
    """Observations of one circle episode driven by ``policy`` (its state carried along)."""
    env = gym.make("SphereRoll-v1", task="circle", control_dt=0.1)
    obs, _ = env.reset(seed=seed)
    state, out = None, []
    for k in range(steps):
        out.append(obs)
        action, state = policy.predict(obs, state, np.array([k == 0]))
        obs, *_ = env.step(action)
    return np.array(out)


def run(tmp_path, name, source, warmup):
    yml = tmp_path / "recurrent_ppo.yml"
    yml.write_text(ENTRY)
    args = tr.Args(
        algo="recurrent_ppo",
        env="SphereRoll-v1",
        control_dt=0.1,
        timesteps=192,
        seed=0,
        out=str(tmp_path / name),
        hyperparams_file=str(yml),
        init_from=str(source),
        critic_warmup=warmup,
        eval_freq=0,
        checkpoint_freq=0,
        progress=False,
    )
    tr.train(args)
    model = RecurrentPPO.load(str(tmp_path / name / "final_model.zip"), device="cpu")
    with open(tmp_path / name / "final_vecnormalize.pkl", "rb") as fh:
        vecnorm = pickle.load(fh)
    return model, vecnorm


def test_fine_tuning_starts_as_the_student_and_exports_what_recurrentppo_predicts(tmp_path):
    source = student(tmp_path)
    agent = load_policy(source)
    obs = episode_observations(agent)
    model, vecnorm = run(tmp_path, "warm", source, warmup=10_000)
    exported = policy_from_sb3(model, vecnorm, env_id="SphereRoll-v1", control_dt=0.1)
    assert isinstance(exported, RecurrentPolicy)
    # sb3-contrib's own predict, on the observations as VecNormalize hands them to it
    state, theirs, ours, mine = None, [], [], None
    for k, o in enumerate(obs):
        start = np.array([k == 0])
        action, state = model.predict(
            vecnorm.normalize_obs(o[None]), state, start, deterministic=True
        )
        theirs.append(action[0])
        action, mine = exported.predict(o, mine, start)
        ours.append(action)
    np.testing.assert_allclose(ours, theirs, atol=1e-5)
    # during the critic's warm-up the actor (its LSTM too) does not move: still the student
    state, before = None, []
    for k, o in enumerate(obs):
        action, state = agent.predict(o, state, np.array([k == 0]))
        before.append(action)
    np.testing.assert_allclose(ours, before, atol=1e-5)


def test_without_warmup_the_lstm_actor_trains(tmp_path):
    source = student(tmp_path)
    agent = load_policy(source)
    model, vecnorm = run(tmp_path, "moved", source, warmup=0)
    moved = policy_from_sb3(model, vecnorm, env_id="SphereRoll-v1", control_dt=0.1)
    lstm_before = agent.actor.lstm.weight_hh_l0.detach()
    assert (moved.actor.lstm.weight_hh_l0.detach() - lstm_before).abs().max() > 1e-6


def test_init_from_refuses_an_agent_of_the_other_kind(tmp_path):
    source = student(tmp_path)
    yml = tmp_path / "ppo.yml"
    plain = ENTRY.replace("MlpLstmPolicy", "MlpPolicy")
    yml.write_text(plain.replace("    lstm_hidden_size: 8\n    n_lstm_layers: 1\n", ""))
    with pytest.raises(ValueError, match="init_from must be a ppo agent"):
        tr.train(
            tr.Args(
                algo="ppo",
                env="SphereRoll-v1",
                control_dt=0.1,
                timesteps=64,
                out=str(tmp_path / "ppo"),
                hyperparams_file=str(yml),
                init_from=str(source),
                eval_freq=0,
                checkpoint_freq=0,
                progress=False,
            )
        )
