"""DAgger against its expert: a student of the decoupled LQR tracks as the LQR does."""

import numpy as np
import pytest

from agents.distill import DaggerConfig, collect, dagger, fit_actor
from agents.shipped import export_policy
from baselines import LQR
from sphere_env.rollout import rollout_vector


def test_dagger_student_tracks_steps_like_its_expert():
    config = DaggerConfig(
        env_id="SphereRoll-v1", tasks=("step",), rounds=2, episodes=24, epochs=40, seed=0
    )
    expert = LQR(0.1)
    student, history = dagger(config, expert, lambda obs: obs, log=lambda _: None)
    assert [h["round"] for h in history] == [0, 1]
    assert history[-1]["samples"] == 2 * 24 * 100  # 10 s steps: 100 labelled observations
    assert history[-1]["label_rms"] < 0.05
    seeds = list(range(5))  # evaluation seeds, disjoint from the training ones (10000 on)
    final = {}
    for name, policy in (("expert", expert), ("student", student)):
        records = rollout_vector("SphereRoll-v1", seeds, policy, 0.1, task="step")
        final[name] = [np.linalg.norm(r["reference"][-1] - r["position"][-1]) for r in records]
    assert max(final["expert"]) < 0.01
    assert max(final["student"]) < 0.03  # the fit's small action error, not a failure
    # the student acts like a shipped agent: a batch gives what one-by-one calls give
    obs = np.random.default_rng(0).normal(size=(4, 14)).astype(np.float32)
    batch = student.predict(obs)[0]
    np.testing.assert_allclose(batch, [student.predict(o)[0] for o in obs], atol=1e-6)


def test_dagger_config_rejects_bad_counts():
    with pytest.raises(ValueError, match="rounds"):
        DaggerConfig(rounds=0)
    with pytest.raises(ValueError, match="learning_rate"):
        DaggerConfig(learning_rate=-1.0)


def test_dagger_refines_an_agent_from_its_weights(tmp_path):
    # the agent to refine: a short student of the LQR, which still errs
    first = DaggerConfig(
        env_id="SphereRoll-v1", tasks=("step",), rounds=1, episodes=12, epochs=10, seed=0
    )
    expert = LQR(0.1)
    agent, _ = dagger(first, expert, lambda obs: obs, log=lambda _: None)
    path = export_policy(agent, tmp_path)
    episodes = collect(first, "step", range(20000, 20024), expert, lambda o: o, None)
    visited = np.concatenate([o for o, _ in episodes])
    labels = np.concatenate([a for _, a in episodes])

    # a refit that cannot move keeps the agent: its weights are the start, its sizes and
    # frozen normalization carried over (hidden=(8,) is not used)
    still = DaggerConfig(
        env_id="SphereRoll-v1",
        tasks=("step",),
        rounds=1,
        episodes=4,
        epochs=1,
        learning_rate=1e-12,
        hidden=(8,),
        init_from=str(path),
        first_seed=30000,
    )
    kept, _ = dagger(still, expert, lambda o: o, log=lambda _: None)
    assert kept.metadata["hidden"] == agent.metadata["hidden"]
    assert kept.metadata["obs_norm"] == agent.metadata["obs_norm"]
    np.testing.assert_allclose(kept.predict(visited)[0], agent.predict(visited)[0], atol=1e-5)

    # a real refit from the agent's weights fits the expert's labels better than the agent
    refined = fit_actor(episodes, DaggerConfig(epochs=40), agent.metadata["obs_norm"], agent)
    before = np.sqrt(np.mean((agent.predict(visited)[0] - labels) ** 2))
    after = np.sqrt(np.mean((refined.predict(visited)[0] - labels) ** 2))
    assert after < 0.5 * before


def test_dagger_refuses_an_agent_of_another_env(tmp_path):
    config = DaggerConfig(env_id="SphereRoll-v1", tasks=("step",), rounds=1, episodes=2, epochs=1)
    agent, _ = dagger(config, LQR(0.1), lambda obs: obs, log=lambda _: None)
    path = export_policy(agent, tmp_path)
    with pytest.raises(ValueError, match="init_from must be an agent of SphereRoll-v0"):
        dagger(DaggerConfig(env_id="SphereRoll-v0", init_from=str(path)), LQR(0.1), lambda o: o)
    with pytest.raises(ValueError, match="init_from must be a shipped-format agent"):
        dagger(DaggerConfig(init_from=str(tmp_path / "missing.pt")), LQR(0.1), lambda o: o)
