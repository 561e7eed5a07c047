"""DAgger against its expert: a student of the decoupled LQR tracks as the LQR does."""

import numpy as np
import pytest

from agents.distill import DaggerConfig, dagger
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
