"""studies.benchmark: smoke run on a tiny grid, metrics, configuration checks."""

import csv
import dataclasses
import json

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
pytest.importorskip("scipy")
pytest.importorskip("matplotlib")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.vec_env import VecNormalize  # noqa: E402

from agents.envs import make_sb3_env  # noqa: E402
from agents.pretrained import export_policy, policy_from_sb3  # noqa: E402
from studies import benchmark as bm  # noqa: E402


@pytest.fixture(scope="module")
def agent_dir(tmp_path_factory):
    """A (random, untrained) PPO agent in the shipped format, so the RL column is exercised."""
    d = tmp_path_factory.mktemp("agents")
    env = VecNormalize(make_sb3_env("SphereRoll-v1", "mixed", 3, control_dt=0.1))
    model = PPO("MlpPolicy", env, seed=0, device="cpu", policy_kwargs={"net_arch": [8]})
    export_policy(policy_from_sb3(model, env, env_id="SphereRoll-v1", control_dt=0.1), d)
    return d


def test_quick_benchmark_writes_everything(tmp_path, agent_dir):
    bm.main(
        ["--quick", "--out", str(tmp_path), "--pretrained-dir", str(agent_dir), "--no-progress"]
    )
    for name in (
        "results.csv",
        "summary.csv",
        "results.json",
        "paths.png",
        "step_responses.png",
        "errors.png",
        "paper_circle_table.md",
    ):
        assert (tmp_path / name).stat().st_size > 0, name
    rows = list(csv.DictReader(open(tmp_path / "results.csv")))
    policies = {r["policy"] for r in rows}
    assert policies == {"CT-paper", "CT-tuned", "FuzzyPD", "LQR", "LQR-tuned", "PPO"}  # no SAC
    doc = json.loads((tmp_path / "results.json").read_text())
    assert {r["condition"] for r in doc["rows"]} == {"nominal", "disturbance"}
    lqr = [
        r
        for r in doc["rows"]
        if r["policy"] == "LQR" and r["task"] == "paper_circle" and r["condition"] == "nominal"
    ]
    assert len(lqr) == 1 and 0.005 < lqr[0]["rms_error"] < 0.05  # LQR tracks the circle
    assert not lqr[0]["failed"]
    # On v1 the paper's computed-torque PD runs away (unstable internal dynamics).
    ct = [r for r in doc["rows"] if r["policy"] == "CT-paper" and r["condition"] == "nominal"]
    assert all(r["failed"] for r in ct)
    best = doc["best_on_paper_circle"][0]
    assert best["best_classical"] == "LQR-tuned" and best["best_learned"] == "PPO"
    tuned = next(
        r
        for r in doc["rows"]
        if r["policy"] == "LQR-tuned"
        and r["task"] == "paper_circle"
        and r["condition"] == "nominal"
    )
    assert tuned["rms_error"] < lqr[0]["rms_error"]
    step = next(r for r in doc["rows"] if r["task"] == "step" and r["policy"] == "LQR")
    assert 0 < step["rise_time"] < 5 and step["settling_time"] < 10


def test_vector_and_single_rollouts_agree():
    policy = bm.make_policy("LQR", "SphereRoll-v1", 0.15)
    vec = bm.run_vector("SphereRoll-v1", 0.15, "circle", [4, 5], policy, {})
    single = bm.run_single("SphereRoll-v1", 0.15, "circle", [4, 5], policy, {})
    for v, s in zip(vec, single, strict=True):
        np.testing.assert_allclose(v["position"], s["position"], atol=1e-9)
        np.testing.assert_allclose(v["torque"], s["torque"], atol=1e-9)
    assert not np.allclose(vec[0]["reference"], vec[1]["reference"])  # two random circles


def test_step_metrics_of_a_perfect_step():
    t = np.arange(11) * 0.1
    pos = np.zeros((11, 2))
    pos[3:, 0] = 0.2  # jumps to the target at 0.3 s
    rec = {
        "position": pos,
        "reference": np.tile([0.2, 0.0], (11, 1)),
        "torque": np.zeros((10, 2)),
        "dt": 0.1,
        "nonfinite": False,
    }
    m = bm.episode_metrics(rec, "step")
    assert m["overshoot"] == 0 and m["settling_time"] == pytest.approx(t[3])
    assert m["rms_error"] == pytest.approx(0.2 * np.sqrt(3 / 11))


def test_bad_config_raises():
    with pytest.raises(ValueError, match="tasks must be drawn from"):
        bm.check_config(dataclasses.replace(bm.QUICK, tasks=("spiral",)))
    with pytest.raises(ValueError, match="policies"):
        bm.check_config(dataclasses.replace(bm.QUICK, policies=("MPC",)))
    with pytest.raises(ValueError, match="control_dts"):
        bm.check_config(dataclasses.replace(bm.QUICK, control_dts=(0.0,)))
