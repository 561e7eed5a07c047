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
from agents.storage import make_storage  # noqa: E402
from agents.tune import main, overrides_of  # noqa: E402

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
    # --trials 0 only writes the best file of the study as it stands; its header gives the
    # steps the best trial ran, not the export call's --timesteps (here the default).
    without_steps = [a for a in TINY if a not in ("--timesteps", "1024")]
    assert main([*without_steps, "--trials", "0", *common]) == 0
    assert len(optuna.load_study(study_name="s", storage=storage).trials) == 3
    header = (tmp_path / "s" / "best_ppo.yml").read_text().splitlines()[0]
    assert f"after {study.best_trial.user_attrs['timesteps']} steps" in header
    assert study.best_trial.user_attrs["timesteps"] <= 1024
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


def test_tracking_score_is_the_rms_error_of_a_rollout():
    """The trial score against an independent rollout: single envs, SB3's own predict on
    VecNormalize's observations, the RMS of the recorded positions (baselines.metrics), a
    failed episode (error reaching 1 m) counted as the penalty."""
    import gymnasium as gym
    import numpy as np
    from stable_baselines3 import PPO
    from stable_baselines3.common.vec_env import VecNormalize

    from agents.envs import make_sb3_env
    from agents.tune import tracking_score
    from baselines.metrics import tracking_metrics
    from sphere_env.protocol import FAIL_ERROR

    venv = VecNormalize(make_sb3_env("SphereRoll-v1", "mixed", 3, control_dt=0.1))
    model = PPO("MlpPolicy", venv, n_steps=64, batch_size=64, n_epochs=1, seed=0, device="cpu")
    model.learn(192)  # some observation statistics and moved weights
    venv.training = False
    scale = 0.3
    seeds, tasks = (100, 101), ("step", "circle")
    plants = {"nominal": None, "randomized": {"sphere_mass": 0.2, "pendulum_mass": 0.2}}
    score = tracking_score(
        model, "SphereRoll-v1", 0.1, action_scale=scale, seeds=seeds, tasks=tasks, plants=plants
    )

    rms = []
    for randomize in plants.values():
        for task in tasks:
            env = gym.make("SphereRoll-v1", task=task, control_dt=0.1, randomize=randomize)
            for seed in seeds:
                obs, info = env.reset(seed=seed)
                pos, ref, done = [info["position"]], [info["reference"]], False
                while not done:
                    action, _ = model.predict(venv.normalize_obs(obs), deterministic=True)
                    obs, _, terminated, truncated, info = env.step(scale * action)
                    pos.append(info["position"])
                    ref.append(info["reference"])
                    done = terminated or truncated
                metrics = tracking_metrics(np.array(pos), np.array(ref))
                if task == "step":  # the RMS itself is compared here
                    assert metrics["max_error"] < FAIL_ERROR
                # the untrained policy loses the circle: the penalty is compared there, 1 m
                # plus the fraction of the episode left when the error first reached 1 m
                dist = np.linalg.norm(np.array(pos) - np.array(ref), axis=1)
                if metrics["max_error"] < FAIL_ERROR:
                    rms.append(metrics["rms_error"])
                else:
                    k = int(np.flatnonzero(dist >= FAIL_ERROR)[0])
                    rms.append(FAIL_ERROR * (1 + (len(dist) - k) / len(dist)))
            env.close()
    assert score == pytest.approx(-np.mean(rms), rel=1e-4)


def test_search_spaces_hold_the_training_reward_and_randomization():
    from agents.arguments import env_kwargs, hyperparams_of
    from agents.tune import SEARCH_SPACES, TuneArgs, _train_args

    for algo, batch in (("ppo", 1024), ("sac", 256), ("tqc", 256)):
        trial = optuna.trial.FixedTrial(
            {
                "learning_rate": 3e-4, "n_steps": 128 if algo == "ppo" else 3,
                "batch_size": batch, "n_epochs": 5,
                "gae_lambda": 0.95, "clip_range": 0.2, "gamma_horizon": 4.0,
                "log_std_init": -1.0, "net_width": 64, "tau": 0.01, "target_entropy": -2.0,
                "action_scale": 0.4, "reward_scale": 1.0,
                "squared_error_weight": 10.0, "randomize_range": 0.3,
                "top_quantiles_to_drop_per_net": 5, "action_curve": "cubic",
            }
        )  # fmt: skip
        overrides = [f"{k}={v}" for k, v in SEARCH_SPACES[algo](trial).items()]
        assert "squared_error_weight=10.0" in overrides
        assert ("top_quantiles_to_drop_per_net=5" in overrides) == (algo == "tqc")
        args = _train_args(TuneArgs(algo=algo), overrides, Path("unused"))
        _, own, _ = hyperparams_of(args)
        assert own["squared_error_weight"] == 10.0
        assert own.get("action_curve") == (None if algo == "ppo" else "cubic")
        # the randomization reaches the env's arguments
        assert env_kwargs(args, own)["randomize"] == {"sphere_mass": 0.3, "pendulum_mass": 0.3}


def _resolved(entry, control_dt=0.1):
    own, kwargs = resolve_hyperparams(entry, control_dt)
    lr = kwargs["learning_rate"]
    kwargs["learning_rate"] = lr(1.0) if callable(lr) else lr
    return own, kwargs


@pytest.mark.parametrize(
    ("algo", "path"),
    [
        ("ppo", None),
        ("sac", None),
        ("tqc", None),
        ("sac", ROOT / "agents" / "hyperparams" / "sac_randomized.yml"),
        ("ppo", ROOT / "agents" / "hyperparams" / "tuned" / "ppo_SphereRoll-v0_dt0.1.yml"),
    ],
)
def test_entry_params_replay_the_entry(algo, path):
    """A YAML entry's search-space parameters, replayed through the search space, give the
    entry back: the first trial of --enqueue-defaults trains with the file's own settings."""
    from agents.hyperparameters import apply_overrides
    from agents.tune import entry_params

    env = "SphereRoll-v0" if path is not None and "v0" in path.name else "SphereRoll-v1"
    entry = load_hyperparams(algo, env, path)
    replayed = apply_overrides(entry, overrides_of(entry_params(algo, entry), algo))
    own, kwargs = _resolved(entry)
    own_r, kwargs_r = _resolved(replayed)
    # the replay writes the reward weight and the randomization out, 0 where the entry has none,
    # and the SAC family's action curve, linear where the entry has none
    nominal = {"sphere_mass": 0.0, "pendulum_mass": 0.0}
    expected = {
        **own,
        "squared_error_weight": own.get("squared_error_weight", 0.0),
        "randomize": own.get("randomize", nominal),
    }
    if algo != "ppo":
        expected["action_curve"] = own.get("action_curve", "linear")
    assert own_r == expected
    assert kwargs_r.keys() == kwargs.keys()
    for key, value in kwargs.items():
        assert kwargs_r[key] == (pytest.approx(value) if isinstance(value, float) else value), key


def test_entry_params_match_a_study_that_enqueued_the_defaults():
    """The recorded PPO study of SphereRoll-v0 at 0.15 s enqueued ppo.yml's values as trial 0
    by hand; entry_params gives the same parameters."""
    import json

    from agents.tune import entry_params

    record = json.loads(
        (ROOT / "agents/hyperparams/tuned/ppo_SphereRoll-v0_dt0.15.study.json").read_text()
    )
    trial0 = next(t for t in record["trials"] if t["number"] == 0)
    assert entry_params("ppo", load_hyperparams("ppo", "SphereRoll-v0")) == pytest.approx(
        trial0["params"]
    )


def test_a_trial_from_before_a_choice_was_offered_replays_with_its_default():
    """The SBX TQC study of SphereRoll-v0 at 0.1 s found its best trial before the search
    space offered ``action_curve``; replayed, that trial maps actions linearly, as it trained,
    and gives the settings its worker wrote into the shipped file at the time."""
    import json

    from agents.hyperparameters import apply_overrides

    tuned = ROOT / "agents/hyperparams/tuned"
    record = json.loads((tuned / "sbx_tqc_SphereRoll-v0_dt0.1.study.json").read_text())
    params = record["best_params"]
    assert "action_curve" not in params
    overrides = overrides_of(params, "sbx_tqc")
    assert "action_curve=linear" in overrides
    replayed = apply_overrides(load_hyperparams("sbx_tqc", "SphereRoll-v0"), overrides)
    shipped = load_hyperparams(
        "sbx_tqc", "SphereRoll-v0", tuned / "sbx_tqc_SphereRoll-v0_dt0.1.yml"
    )
    for key in ("learning_rate", "target_entropy", "action_scale", "batch_size", "randomize"):
        assert replayed[key] == pytest.approx(shipped[key]), key


def test_entry_params_refuse_an_entry_outside_the_search_space():
    from agents.tune import entry_params

    entry = load_hyperparams("sac", "SphereRoll-v1")
    with pytest.raises(ValueError, match=r"net_width must be one of \(64, 128, 256\), got 100"):
        entry_params("sac", {**entry, "policy_kwargs": {"net_arch": [100, 100]}})
    with pytest.raises(ValueError, match="randomize must be both masses"):
        entry_params("sac", {**entry, "randomize": {"sphere_mass": 0.1}})


def test_enqueue_defaults_makes_trial_0_the_yaml_entry(tmp_path):
    """--trials 0 --enqueue-defaults creates the study with the entry's values waiting as its
    first trial (a later worker's first trial runs them)."""
    from agents.tune import entry_params

    journal = tmp_path / "study.log"
    argv = ["--algo", "sac", "--trials", "0", "--enqueue-defaults", "--storage", str(journal),
            "--study-name", "defaults", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    assert main(argv) == 0  # joining again enqueues nothing more
    study = optuna.load_study(study_name="defaults", storage=make_storage(str(journal)))
    assert len(study.trials) == 1
    assert study.trials[0].state == optuna.trial.TrialState.WAITING
    assert study.trials[0].system_attrs["fixed_params"] == pytest.approx(
        entry_params("sac", load_hyperparams("sac", "SphereRoll-v1"))
    )


def test_retry_interrupted_fails_running_trials_and_queues_their_values(tmp_path):
    """A worker stopped mid-trial leaves it running; --retry-interrupted fails it and queues its
    parameters again, while a worker without the flag leaves it alone."""
    journal = tmp_path / "study.log"
    storage = make_storage(str(journal))
    study = optuna.create_study(study_name="cut", storage=storage, direction="maximize")
    cut = study.ask()
    rate = cut.suggest_float("learning_rate", 1e-5, 1e-3, log=True)
    argv = ["--algo", "sac", "--trials", "0", "--storage", str(journal),
            "--study-name", "cut", "--out", str(tmp_path)]  # fmt: skip
    assert main(argv) == 0
    trials = optuna.load_study(study_name="cut", storage=make_storage(str(journal))).trials
    assert [t.state for t in trials] == [optuna.trial.TrialState.RUNNING]
    assert main([*argv, "--retry-interrupted"]) == 0
    trials = optuna.load_study(study_name="cut", storage=make_storage(str(journal))).trials
    assert [t.state for t in trials] == [
        optuna.trial.TrialState.FAIL,
        optuna.trial.TrialState.WAITING,
    ]
    assert trials[1].system_attrs["fixed_params"] == {"learning_rate": rate}
    assert trials[1].user_attrs["retry_of"] == 0
    assert main([*argv, "--retry-interrupted"]) == 0  # nothing running: nothing more queued
    assert len(optuna.load_study(study_name="cut", storage=make_storage(str(journal))).trials) == 2
