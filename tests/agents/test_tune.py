"""agents.tune: workers sharing one Optuna journal file, pruning, and the best-parameter file."""

from __future__ import annotations

import os
import subprocess
import sys
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")

from agents.hyperparameters import load_hyperparams, resolve_hyperparams  # noqa: E402
from agents.tune import main, make_storage, overrides_of  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
# A tiny PPO: 4 envs x 64 steps per rollout, two evaluations of 2 episodes per trial.
TINY = [
    "--algo", "ppo", "--timesteps", "1024", "--n-envs", "4", "--eval-freq", "512",
    "--eval-episodes", "2", "--startup-trials", "1",
    "--hyperparams", "n_steps=64", "batch_size=128", "n_epochs=1",
]  # fmt: skip


@pytest.mark.slow
def test_two_workers_share_one_journal_file(tmp_path):
    journal = tmp_path / "shared" / "study.log"
    worker = [
        sys.executable, "-m", "agents.tune", *TINY, "--trials", "3",
        "--storage", str(journal), "--study-name", "shared", "--out", str(tmp_path / "runs"),
    ]  # fmt: skip
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    procs = [
        subprocess.Popen(worker, cwd=tmp_path, env=env, stderr=subprocess.PIPE, text=True)
        for _ in range(2)
    ]
    for proc in procs:
        _, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err

    study = optuna.load_study(study_name="shared", storage=make_storage(str(journal)))
    trials = study.trials
    assert len(trials) == 6  # each worker ran its 3 trials: none lost
    assert sorted(t.number for t in trials) == list(range(6))  # none twice
    finished = {optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED}
    assert all(t.state in finished for t in trials)
    # Every trial trained in its own folder, and its reports are the evaluations it ran.
    dirs = [t.user_attrs["run_dir"] for t in trials]
    assert len(set(dirs)) == 6 and all((Path(d) / "run.json").exists() for d in dirs)
    for t in trials:
        assert set(t.intermediate_values) <= {512, 1024} and t.intermediate_values
        if t.state == optuna.trial.TrialState.COMPLETE:
            assert t.value == pytest.approx(max(t.intermediate_values.values()))

    # The best file is a hyperparameter file agents.train reads, with the best trial's values
    # and the fixed ones.
    best = study.best_trial
    path = tmp_path / "runs" / "shared" / "best_ppo.yml"
    hp = load_hyperparams("ppo", "SphereRoll-v1", path)
    assert hp["n_envs"] == 4 and hp["n_steps"] == 64 and hp["n_epochs"] == 1
    assert hp["gae_lambda"] == best.params["gae_lambda"]
    assert hp["policy_kwargs"]["log_std_init"] == pytest.approx(best.params["log_std_init"])
    assert hp["learning_rate"] == f"lin_{best.params['learning_rate']:.3g}"
    resolve_hyperparams(hp, 0.1)


@pytest.mark.slow
def test_export_only_and_prune(tmp_path, capsys):
    storage = f"sqlite:///{tmp_path / 'study.db'}"
    common = ["--storage", storage, "--study-name", "s", "--out", str(tmp_path)]
    assert main([*TINY, "--trials", "3", "--sampler-seed", "1", *common]) == 0
    study = optuna.load_study(study_name="s", storage=storage)
    assert len(study.trials) == 3
    (tmp_path / "s" / "best_ppo.yml").unlink()
    # --trials 0 only writes the best file of the study as it stands.
    assert main([*TINY, "--trials", "0", *common]) == 0
    assert len(optuna.load_study(study_name="s", storage=storage).trials) == 3
    assert (tmp_path / "s" / "best_ppo.yml").exists()
    # The replayed search space gives the overrides the trial trained with.
    best = study.best_trial
    assert f"gae_lambda={best.params['gae_lambda']}" in overrides_of(best.params, "ppo")


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--algo", "td3"], "algo must be one of"),
        (["--algo", "ppo", "--storage", "study.db"], "storage must be a database URL"),
        (["--algo", "ppo", "--trials", "-1"], "trials must be"),
        (["--algo", "ppo", "--env", "Pendulum-v1"], "env must be one of"),
        (["--algo", "ppo", "--eval-freq", "0"], "eval_freq must be"),
    ],
)
def test_bad_arguments_are_one_line_errors(argv, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(argv)
    assert exc.value.code == 2
    assert message in capsys.readouterr().err
    assert list(tmp_path.iterdir()) == []  # nothing written


def test_a_pruned_trial_stops_training_at_the_evaluation(tmp_path):
    from agents.tune import TuneArgs, objective

    args = TuneArgs(
        algo="ppo", timesteps=2048, n_envs=4, eval_freq=512, eval_episodes=2,
        hyperparams=["n_steps=64", "batch_size=128", "n_epochs=1"], out=str(tmp_path),
    )  # fmt: skip
    # Any mean reward is below this threshold, so the first report prunes the trial.
    study = optuna.create_study(direction="maximize", pruner=optuna.pruners.ThresholdPruner(1e9))
    study.optimize(lambda trial: objective(args, trial), n_trials=1)
    trial = study.trials[0]
    assert trial.state == optuna.trial.TrialState.PRUNED
    assert list(trial.intermediate_values) == [512]
    assert trial.user_attrs["timesteps"] < 1024  # stopped after the first evaluation
