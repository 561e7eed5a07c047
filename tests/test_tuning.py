"""The shared tuning objective (sphere_env.protocol), the classical tuner, the tuned values."""

from __future__ import annotations

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("scipy")

from baselines import LQR, rollout  # noqa: E402
from baselines.metrics import tracking_metrics  # noqa: E402
from sphere_env.protocol import (  # noqa: E402
    FAIL_PENALTY,
    TRAIN_SEEDS,
    episode_scores,
    penalized_rms,
)


def test_penalized_rms_by_hand():
    errors = np.array(
        [[0.1, 0.2, 0.0, 1.5], [0.3, 1.0, np.nan, 0.0], [0.5, 0.1, 0.0, 0.0], [0.0, 0.0, 0.0, 0.0]]
    )
    valid = np.array([[1, 1, 1, 1], [1, 1, 1, 1], [0, 1, 1, 1], [0, 1, 1, 1]], dtype=bool)
    out = penalized_rms(errors, valid)
    assert out[0] == pytest.approx(np.sqrt((0.01 + 0.09) / 2))  # the invalid 0.5 left out
    assert out[1] == pytest.approx(1.0 + 3 / 4)  # reached 1 m at entry 1 of 4
    assert out[2] == pytest.approx(1.0 + 3 / 4)  # not finite at entry 1 of 4
    assert out[3] == pytest.approx(FAIL_PENALTY)  # failed at the start: the largest score
    with pytest.raises(ValueError, match="shape"):
        penalized_rms(errors, valid[:2])
    with pytest.raises(ValueError, match="prefix"):
        penalized_rms(errors, ~valid)


def test_episode_scores_match_single_env_rollouts():
    """Vector-env scores against baselines.rollout in single envs, randomized plants."""
    randomize = {"sphere_mass": 0.2, "pendulum_mass": 0.2}
    policy = LQR(0.1, model="rolling")
    seeds = TRAIN_SEEDS[:3]
    scores, steps = episode_scores(policy, "SphereRoll-v1", 0.1, "line", seeds, randomize)
    env = gym.make("SphereRoll-v1", task="line", control_dt=0.1, randomize=randomize)
    expected = []
    for seed in seeds:
        rec = rollout(env, policy, seed=seed)
        m = tracking_metrics(rec["position"], rec["reference"])
        assert m["max_error"] < 1.0
        expected.append(m["rms_error"])
    assert steps == 3 * env.unwrapped.max_steps
    np.testing.assert_allclose(scores, expected, rtol=1e-9)


def test_tuned_params_load_and_refuse_bad_input():
    from baselines.tuned import tuned_entry, tuned_params

    params = tuned_params("lqr", "SphereRoll-v1", 0.1)
    assert params["model"] == "rolling" and len(params["state_weights"]) == 4
    LQR(0.1, **params)  # constructor arguments
    entry = tuned_entry("lqr", "SphereRoll-v1", 0.1)
    assert entry["budget"]["trials"] >= 1 and entry["budget"]["env_steps"] > 0
    with pytest.raises(ValueError, match="controller must be one of"):
        tuned_params("pid", "SphereRoll-v1", 0.1)
    with pytest.raises(ValueError, match="env_id must be one of"):
        tuned_params("lqr", "CartPole-v1", 0.1)
    with pytest.raises(ValueError, match="control_dt must be one of"):
        tuned_params("lqr", "SphereRoll-v1", 0.123)
    with pytest.raises(ValueError, match="control_dt must be a period"):
        tuned_params("lqr", "SphereRoll-v1", -1.0)


def test_tuner_finds_no_worse_than_the_default():
    pytest.importorskip("optuna")
    from studies.tuning import tune_family

    kwargs = {"seeds": TRAIN_SEEDS[:2], "tasks": ("step",), "plants": {"nominal": None}}
    result = tune_family("lqr", "SphereRoll-v1", 0.15, trials=4, sampler_seed=0, **kwargs)
    # the default is trial 0 of the study; the best (rounded, re-scored) is at most a little above
    assert result["score_m"] <= result["default_score_m"] * 1.01
    assert result["budget"]["trials"] == 4 and result["budget"]["env_steps"] > 0
    with pytest.raises(ValueError, match="family must be one of"):
        tune_family("pid", "SphereRoll-v1", 0.15, trials=1)
