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


@pytest.mark.slow
def test_optimum_is_replayed_on_each_robot_that_shares_it():
    """The study's car optimum of a path equals baselines' own solve, and its replay is made
    on each sharing robot's own MuJoCo model (a lighter robot follows the plan differently)."""
    pytest.importorskip("casadi")
    import numpy as np

    from baselines.car_optimum import car_model, car_optimal_tracking, replay_in_mujoco
    from sphere_env.trajectories import evaluate

    robots = ["paper's robot", "masses -20 %"]
    assert car_model(follower3d.ROBOTS[robots[1]]) == car_model(None)  # one shared solve
    (study,) = follower3d.car_optimum(robots[0], "line", [1], robots)
    trajectory, episode_time = follower3d._path("line", 1)
    times = np.arange(round(episode_time / 0.1) + 1) * 0.1
    reference = np.array([evaluate(trajectory, t)[:2] for t in times])
    result = car_optimal_tracking(reference, 0.1, settle_time=3.0)
    assert study["optimum"] == pytest.approx(result["rms_after_settle_m"], rel=1e-9)
    for robot in robots:
        replay = replay_in_mujoco(result, trajectory, 0.1, follower3d.ROBOTS[robot] or None)
        assert study["replay"][robot][0] == pytest.approx(replay["rms_after_settle_m"], rel=1e-9)
    assert study["replay"][robots[0]][0] != study["replay"][robots[1]][0]


@pytest.mark.slow
def test_mujoco_bound_is_baselines_own_search():
    """The study's MuJoCo bound of a path is baselines' own search, on the study's settle
    time; a path it meets within 5 cm needs no second search."""
    import math

    from baselines.mujoco_optimum import mujoco_sampling_tracking

    bound = follower3d.mujoco_bound("line", 2)
    first = mujoco_sampling_tracking("line", 2, 0.1, settle_time=3.0)
    assert first["rms_after_settle_m"] < 0.05
    assert bound["rms"] == first["rms_after_settle_m"]
    assert bound["tilt"] == pytest.approx(math.degrees(first["max_tilt_rad"]), rel=1e-12)


def test_mujoco_bound_runs_the_longer_search_where_the_first_misses(monkeypatch):
    """Where the default search stays above 5 cm the longer one runs, and the better counts."""
    import baselines.mujoco_optimum as module

    searches = []

    def search(task, seed, control_dt, params=None, **kwargs):
        searches.append(kwargs)
        return {"rms_after_settle_m": 0.08 if len(searches) == 1 else 0.06, "max_tilt_rad": 0.0}

    monkeypatch.setattr(module, "mujoco_sampling_tracking", search)
    assert follower3d.mujoco_bound("circle", 7) == {"rms": 0.06, "tilt": 0.0}
    assert len(searches) == 2
    assert searches[1] == {"settle_time": 3.0, **follower3d.LONG_SEARCH}
