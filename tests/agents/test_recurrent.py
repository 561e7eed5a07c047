"""The LSTM actor: its predict against the LSTM equations in numpy, its memory, its files."""

import numpy as np
import pytest
import torch

from agents.distill import DaggerConfig, dagger
from agents.recurrent import RecurrentActor, RecurrentPolicy, fit_recurrent_actor
from agents.shipped import build_actor, export_policy, load_policy, load_pretrained
from baselines import LQR
from sphere_env.rollout import rollout_vector

OBS, ACT, WIDTH = 5, 2, 8


def metadata(**extra):
    return {
        "format": 1,
        "algo": "recurrent_ppo",
        "env_id": "SphereRoll-v1",
        "control_dt": 0.1,
        "obs_dim": OBS,
        "act_dim": ACT,
        "hidden": [16],
        "activation": "tanh",
        "squash": "clip",
        "obs_norm": None,
        "lstm_hidden": WIDTH,
        **extra,
    }


def make_policy(seed=0):
    torch.manual_seed(seed)
    return RecurrentPolicy(RecurrentActor(OBS, WIDTH, [16], ACT, "tanh"), metadata())


def numpy_lstm_actions(policy, observations):
    """The actor by hand: PyTorch's LSTM gates (input, forget, cell, output), then the head."""
    p = {k: v.detach().numpy().astype(np.float64) for k, v in policy.actor.state_dict().items()}
    h, c, out = np.zeros(policy.lstm_hidden), np.zeros(policy.lstm_hidden), []
    for x in observations:
        z = p["lstm.weight_ih_l0"] @ x + p["lstm.bias_ih_l0"]
        z = z + p["lstm.weight_hh_l0"] @ h + p["lstm.bias_hh_l0"]
        i, f, g, o = np.split(z, 4)
        sig = lambda v: 1.0 / (1.0 + np.exp(-v))  # noqa: E731
        c = sig(f) * c + sig(i) * np.tanh(g)
        h = sig(o) * np.tanh(c)
        hidden = np.tanh(p["head.0.weight"] @ h + p["head.0.bias"])
        out.append(np.clip(p["head.2.weight"] @ hidden + p["head.2.bias"], -1.0, 1.0))
    return np.array(out)


def test_predict_steps_the_lstm_equations_and_resets_at_episode_start():
    policy = make_policy()
    obs = np.random.default_rng(0).normal(size=(12, OBS))
    expected = numpy_lstm_actions(policy, obs)
    state, got = None, []
    for k, o in enumerate(obs):
        action, state = policy.predict(o, state, np.array([k == 0]))
        got.append(action)
    np.testing.assert_allclose(got, expected, atol=1e-5)
    # a batch of two episodes; the second restarts at step 6 and then repeats the first's start
    batch_state, restarted = None, []
    for k in range(12):
        pair = np.stack([obs[k], obs[k % 6]])
        action, batch_state = policy.predict(pair, batch_state, np.array([k == 0, k % 6 == 0]))
        restarted.append(action[1])
    np.testing.assert_allclose(restarted[6:], expected[:6], atol=1e-5)
    assert state[0].shape == (1, 1, WIDTH) and batch_state[0].shape == (1, 2, WIDTH)


def test_bad_state_is_refused():
    policy = make_policy()
    bad = (np.zeros((1, 3, WIDTH)), np.zeros((1, 3, WIDTH)))
    with pytest.raises(ValueError, match="state must be"):
        policy.predict(np.zeros((2, OBS)), bad)
    with pytest.raises(ValueError, match="deterministic"):
        policy.predict(np.zeros(OBS), deterministic=False)


def test_files_round_trip_and_load_by_algo(tmp_path):
    policy = make_policy(seed=3)
    path = export_policy(policy, tmp_path)
    assert path.name == "recurrent_ppo_SphereRoll-v1_dt0.1.pt"
    by_algo = load_pretrained("recurrent_ppo", "SphereRoll-v1", 0.1, directory=tmp_path)
    for loaded in (load_policy(path), by_algo):
        assert isinstance(loaded, RecurrentPolicy)
        obs = np.random.default_rng(1).normal(size=(8, OBS))
        np.testing.assert_allclose(numpy_lstm_actions(loaded, obs), numpy_lstm_actions(policy, obs))


def test_lstm_fit_learns_what_a_memoryless_fit_cannot():
    """A cue shown at the first step only, held as the label to the end: only an actor with
    memory fits it (afterwards the observation says nothing of it, so the best memoryless
    answer is 0)."""
    rng = np.random.default_rng(0)

    def episode():
        obs, cue = rng.normal(size=(30, OBS)), rng.uniform(-1.0, 1.0, size=ACT)
        obs[:, :ACT] = 0.0
        obs[0, :ACT] = cue
        return obs, np.repeat(0.8 * cue[None], len(obs), axis=0)

    policy = fit_recurrent_actor(
        [episode() for _ in range(128)], metadata(lstm_hidden=32), 100, 16, 1e-2, seed=0
    )
    test = [episode() for _ in range(32)]
    actions = np.array([numpy_lstm_actions(policy, obs) for obs, _ in test])
    labels = np.array([label for _, label in test])
    lstm_rms = float(np.sqrt(np.mean((actions - labels) ** 2)))
    memoryless_rms = float(np.sqrt(np.mean(labels**2)))
    assert lstm_rms < 0.2 * memoryless_rms


def test_dagger_lstm_student_tracks_steps_like_its_expert():
    config = DaggerConfig(
        env_id="SphereRoll-v1",
        tasks=("step",),
        rounds=2,
        episodes=24,
        epochs=40,
        lstm_hidden=32,
        sequence_batch=8,
        learning_rate=3e-3,
        seed=0,
    )
    student, history = dagger(config, LQR(0.1), lambda obs: obs, log=lambda _: None)
    assert isinstance(student, RecurrentPolicy) and student.algo == "recurrent_ppo"
    assert history[-1]["samples"] == 2 * 24 * 100
    records = rollout_vector("SphereRoll-v1", list(range(5)), student, 0.1, task="step")
    final = [np.linalg.norm(r["reference"][-1] - r["position"][-1]) for r in records]
    assert max(final) < 0.05


def test_build_actor_is_the_recurrent_head():
    """The head of the LSTM actor is the memoryless actors' MLP (one place for the layout)."""
    head = RecurrentActor(OBS, WIDTH, [16], ACT, "tanh").head
    plain = build_actor(WIDTH, [16], ACT, "tanh")
    assert [type(m) for m in head] == [type(m) for m in plain]
