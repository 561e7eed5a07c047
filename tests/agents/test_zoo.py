"""rl-zoo3 runs SphereRoll with the shipped hyperparameter files (skipped without rl_zoo3)."""

import math
import os
import subprocess
import sys

import pytest
import yaml

pytest.importorskip("rl_zoo3")

from agents import zoo  # noqa: E402
from agents.hyperparameters import load_hyperparams  # noqa: E402


def test_zoo_files_cover_both_envs_and_match_modules():
    for algo in ("ppo", "sac"):
        table = zoo.load(algo)
        assert {"SphereRoll-v0", "SphereRoll-v1"} <= set(table)
        with open(zoo.ZOO_DIR / f"{algo}.yml") as fh:
            assert yaml.safe_load(fh) == table
        # The zoo's gamma is agents.train's gamma_horizon at the zoo's control period.
        ours = load_hyperparams(algo, "SphereRoll-v1")
        dt = table["SphereRoll-v1"]["env_kwargs"]["control_dt"]
        assert table["SphereRoll-v1"]["gamma"] == pytest.approx(
            math.exp(-dt / ours["gamma_horizon"]), abs=1e-3
        )
    with pytest.raises(ValueError, match="algo must be one of"):
        zoo.load("td3")


@pytest.mark.slow
def test_rl_zoo_trains_sac_on_sphereroll(tmp_path):
    cmd = [
        sys.executable,
        "-m",
        "rl_zoo3.train",
        "--algo",
        "sac",
        "--env",
        "SphereRoll-v1",
        "--gym-packages",
        "sphere_env",
        "--conf-file",
        "agents.zoo.sac",
        "-n",
        "200",
        "--eval-freq",
        "-1",
        "--save-freq",
        "-1",
        "-f",
        str(tmp_path),
        "--seed",
        "0",
        "--device",
        "cpu",
        "--hyperparams",
        "learning_starts:50",
        "batch_size:16",
    ]
    proc = subprocess.run(
        cmd, capture_output=True, text=True, timeout=240, env={**os.environ, "OMP_NUM_THREADS": "1"}
    )
    assert proc.returncode == 0, proc.stderr[-2000:]
    run = tmp_path / "sac" / "SphereRoll-v1_1"
    assert (run / "SphereRoll-v1.zip").exists()
    assert "env_kwargs={'task': 'circle', 'control_dt': 0.1}" in proc.stdout
