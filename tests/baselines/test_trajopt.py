"""baselines.optimal_tracking: replay in the env reproduces its RMS, it beats every policy, and
no nearby torque sequence does better."""

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("casadi")
pytest.importorskip("osqp")

import sphere_env  # noqa: E402, F401
from baselines import LQR, MPC, rollout  # noqa: E402
from baselines.trajopt import optimal_tracking  # noqa: E402
from sphere_env.trajectories import Circle  # noqa: E402


def replay_rms(env_id, trajectory, control_dt, episode_time, actions, seed=0):
    env = gym.make(env_id, task=trajectory, control_dt=control_dt, episode_time=episode_time)
    _, info = env.reset(seed=seed)
    errors = [info["tracking_error"]]
    for action in actions:
        _, _, terminated, truncated, info = env.step(action)
        errors.append(info["tracking_error"])
    assert truncated and not terminated
    return float(np.sqrt(np.mean(np.square(errors))))


@pytest.mark.slow
@pytest.mark.parametrize(
    "env_id, control_dt", [("SphereRoll-v1", 0.1), ("SphereRoll-v0", 0.15), ("SphereRoll-v1", 0.01)]
)
def test_replay_reproduces_the_rms_and_no_policy_does_better(env_id, control_dt):
    circle, episode_time = Circle(0.5, 10.0), 2.0
    result = optimal_tracking(env_id, circle, control_dt, episode_time)
    actions = result["actions"]
    env = gym.make(env_id, task=circle, control_dt=control_dt, episode_time=episode_time)
    steps = env.unwrapped.max_steps  # ceil(episode_time / control_dt)
    assert actions.shape == (steps, 2) and np.all(np.abs(actions) <= 1.0)
    assert replay_rms(env_id, circle, control_dt, episode_time, actions) == pytest.approx(
        result["rms"], rel=1e-6, abs=1e-9
    )
    model = "rolling" if env_id == "SphereRoll-v1" else "paper"
    for policy in (LQR(control_dt, model=model), MPC(control_dt, model=model)):
        rec = rollout(env, policy, seed=0)
        err = np.linalg.norm(rec["position"] - rec["reference"], axis=1)
        assert result["rms"] < np.sqrt(np.mean(err**2))


@pytest.mark.slow
def test_no_nearby_torque_sequence_does_better():
    """Local optimality checked by the env itself: perturbed sequences replayed score worse."""
    circle = Circle(0.5, 10.0)
    result = optimal_tracking("SphereRoll-v1", circle, 0.1, 2.0)
    rng = np.random.default_rng(0)
    for _ in range(6):
        perturbed = np.clip(result["actions"] + rng.normal(scale=0.01, size=(20, 2)), -1, 1)
        assert replay_rms("SphereRoll-v1", circle, 0.1, 2.0, perturbed) > result["rms"]


@pytest.mark.slow
def test_a_plain_callable_and_a_random_task():
    def line(t):  # a plain callable: position, velocity, acceleration
        return np.array([0.1 * t, 0.05 * t]), np.array([0.1, 0.05]), np.zeros(2)

    result = optimal_tracking("SphereRoll-v1", line, 0.1, 2.0)
    assert replay_rms("SphereRoll-v1", line, 0.1, 2.0, result["actions"]) == pytest.approx(
        result["rms"], rel=1e-6
    )
    step = optimal_tracking("SphereRoll-v0", "step", 0.15, 1.5, seed=3)
    assert replay_rms("SphereRoll-v0", "step", 0.15, 1.5, step["actions"], seed=3) == (
        pytest.approx(step["rms"], rel=1e-6)
    )


def test_bad_arguments():
    with pytest.raises(ValueError, match="env_id must be one of"):
        optimal_tracking("SphereRoll3D-v0", "step", 0.1, 1.0)
    with pytest.raises(ValueError, match="control_dt"):
        optimal_tracking("SphereRoll-v1", "step", 0.0155, 1.0)
    with pytest.raises(ValueError, match="max_iter"):
        optimal_tracking("SphereRoll-v1", "step", 0.1, 1.0, max_iter=0)
