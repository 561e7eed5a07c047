"""studies.follower3d: the batched target figures against single-env rollouts."""

import gymnasium as gym
import pytest

import sphere_env  # noqa: F401
from baselines import PathFollower3D, rollout

pytest.importorskip("mujoco")

from studies.follower3d import targets as follower3d  # noqa: E402


def test_target_study_matches_single_env_rollouts():
    """studies.follower3d's batched figures equal baselines.rollout on single envs."""
    rows = follower3d.run_batch(PathFollower3D(0.1), "step", 0.1, [0, 4], {})
    for row in rows:
        env = gym.make("SphereRoll3D-v1", task="step", control_dt=0.1)
        rec = rollout(env, PathFollower3D(0.1), seed=row["seed"])
        assert row["final_error_m"] == pytest.approx(rec["tracking_error"][-1], abs=1e-12)
        assert row["meets_targets"] == (
            rec["tracking_error"][-1] < 0.05 and row["max_tilt_deg"] < 60
        )
    table = follower3d.summary_table(
        [{**r, "policy": "F", "control_dt": 0.1, "robot": "r", "task": "step"} for r in rows]
        + [
            {**rows[0], "policy": "F", "control_dt": 0.1, "robot": "r", "task": t}
            for t in ("line", "circle", "paper_circle")
        ]
    )
    assert "| F | 0.1 | r | 2/2" in table
