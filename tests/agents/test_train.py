"""agents.train: smoke runs, determinism, resume after an interruption, argument checks."""

import dataclasses
import shlex

import numpy as np
import pytest

pytest.importorskip("stable_baselines3")
torch = pytest.importorskip("torch")

from stable_baselines3 import PPO  # noqa: E402
from stable_baselines3.common.callbacks import BaseCallback  # noqa: E402

from agents import arguments, hyperparameters  # noqa: E402
from agents import envs as agent_envs  # noqa: E402
from agents import train as tr  # noqa: E402
from agents.algos import algorithm  # noqa: E402

TINY = {
    "ppo": [
        "n_steps=32",
        "batch_size=48",
        "n_epochs=2",
        "policy_kwargs.net_arch={pi: [16], vf: [16]}",
    ],
    "sac": [
        # the shipped SAC settings train on raw observations; normalize here too, so the smoke
        # run also covers saving and resuming VecNormalize statistics
        "normalize={norm_obs: true, norm_reward: false, clip_obs: 10.0}",
        "learning_starts=60",
        "batch_size=32",
        "buffer_size=2000",
        "gradient_steps=1",
        "policy_kwargs.net_arch=[16]",
    ],
}
TINY["tqc"] = [*TINY["sac"], "policy_kwargs.n_quantiles=5", "top_quantiles_to_drop_per_net=1"]
TINY["sbx_sac"], TINY["sbx_tqc"] = TINY["sac"], TINY["tqc"]
#: The extra package each algorithm needs beyond stable-baselines3.
NEEDS = {"tqc": "sb3_contrib", "sbx_sac": "sbx", "sbx_tqc": "sbx"}


def _args(tmp_path, algo, name="run", **kw):
    base = dict(
        algo=algo,
        env="SphereRoll-v1",
        task="mixed",
        control_dt=0.15,
        timesteps=288,
        seed=3,
        out=str(tmp_path / name),
        hyperparams=TINY[algo],
        n_envs=3,
        eval_freq=144,
        eval_episodes=3,
        checkpoint_freq=96,
        progress=False,
    )
    base.update(kw)
    return tr.Args(**base)


def _params(run_dir, algo):
    model = algorithm(algo).load(str(run_dir / "final_model.zip"), device="cpu")
    if algo.startswith("sbx_"):  # flax parameters: the actor's, the critics' and their targets
        import jax

        states = [v for k, v in sorted(vars(model.policy).items()) if k.endswith("_state")]
        leaves = jax.tree_util.tree_leaves(
            [(s.params, getattr(s, "target_params", None)) for s in states]
        )
        return torch.cat([torch.tensor(np.array(leaf)).flatten() for leaf in leaves])
    return torch.cat([p.detach().flatten() for p in model.policy.parameters()])


#: SBX compiles its updates at the start of every run: seconds per run, the slow tier.
SBX_SLOW = [pytest.param(a, marks=pytest.mark.slow) for a in ("sbx_sac", "sbx_tqc")]


@pytest.mark.parametrize("algo", ["ppo", "sac", "tqc", *SBX_SLOW])
def test_training_smoke_and_determinism(tmp_path, algo):
    if algo in NEEDS:
        pytest.importorskip(NEEDS[algo])
    rec = tr.train(_args(tmp_path, algo, "a"))
    assert rec["timesteps"] >= 288
    assert rec["gamma"] == pytest.approx(np.exp(-0.15 / 4.0), abs=1e-6)  # gamma_horizon
    out = tmp_path / "a"
    for name in (
        "best_model.zip",
        "best_vecnormalize.pkl",
        "final_model.zip",
        "run.json",
        "best.json",
        "evaluations.npz",
    ):
        assert (out / name).exists(), name
    assert arguments.latest_checkpoint(out / "checkpoints")[0] == 288
    if algo != "ppo":
        assert (out / "checkpoints" / "model_replay_buffer_288_steps.pkl").exists()
    tr.train(_args(tmp_path, algo, "b"))
    tr.train(_args(tmp_path, algo, "c", seed=4))
    a, b, c = (_params(tmp_path / n, algo) for n in "abc")
    assert torch.equal(a, b)  # same seed: the very same network
    assert not torch.equal(a, c)


class _Interrupt(BaseCallback):
    def __init__(self, at):
        super().__init__()
        self.at = at

    def _on_step(self):
        if self.num_timesteps >= self.at:
            raise KeyboardInterrupt
        return True


@pytest.mark.parametrize("algo", ["ppo", "sac", SBX_SLOW[1]])
def test_resume_after_interruption(tmp_path, algo):
    if algo in NEEDS:
        pytest.importorskip(NEEDS[algo])
    args = _args(tmp_path, algo, eval_freq=0, timesteps=384)
    with pytest.raises(KeyboardInterrupt):
        tr.train(args, callbacks=[_Interrupt(at=240)])
    ckpt = arguments.latest_checkpoint(tmp_path / "run" / "checkpoints")
    assert ckpt[0] == 192  # the last checkpoint before the interruption
    rec = tr.train(_args(tmp_path, algo, eval_freq=0, timesteps=384, resume=True))
    assert rec["sessions"][-1]["from_steps"] == 192
    assert rec["sessions"][-1]["resumed"]
    assert rec["timesteps"] == 384
    if algo != "ppo":  # the replay buffer came back with the model
        model = algorithm(algo).load(str(tmp_path / "run" / "final_model.zip"))
        assert model.num_timesteps == 384


def test_overrides_and_schedules():
    hp = hyperparameters.apply_overrides(
        {"a": 1, "policy_kwargs": {"x": 1}},
        ["a=2.5", "policy_kwargs.log_std_init=-1", "b={c: [1, 2]}"],
    )
    assert hp == {"a": 2.5, "policy_kwargs": {"x": 1, "log_std_init": -1}, "b": {"c": [1, 2]}}
    own, kw = hyperparameters.resolve_hyperparams(
        {
            "n_envs": 4,
            "gamma_horizon": 2.0,
            "learning_rate": "lin_1e-3",
            "policy_kwargs": {"activation_fn": "relu"},
        },
        control_dt=0.1,
    )
    assert own == {"n_envs": 4, "gamma_horizon": 2.0}
    assert kw["gamma"] == pytest.approx(np.exp(-0.05))
    assert kw["learning_rate"](0.5) == pytest.approx(5e-4)
    assert kw["policy_kwargs"]["activation_fn"] is torch.nn.ReLU
    with pytest.raises(ValueError, match="hyperparams"):
        hyperparameters.apply_overrides({}, ["novalue"])
    with pytest.raises(ValueError, match="activation_fn"):
        hyperparameters.resolve_hyperparams({"policy_kwargs": {"activation_fn": "swish"}}, 0.1)


@pytest.mark.parametrize(
    "argv, match",
    [
        (["--algo", "dqn"], "algo must be one of"),
        (["--algo", "ppo", "--task", "spiral"], "task must be one of"),
        (["--algo", "ppo", "--control-dt", "-1"], "control_dt"),
        (["--algo", "ppo", "--env", "CartPole-v1"], "env must be"),
    ],
)
def test_bad_arguments_raise_value_error(argv, match):
    with pytest.raises(ValueError, match=match):
        tr.train(tr.parse_args(argv))


def test_tensorboard_flag_needs_the_package(tmp_path, monkeypatch):
    monkeypatch.setattr(arguments.importlib.util, "find_spec", lambda name: None)
    with pytest.raises(ValueError, match="tensorboard"):
        tr.check_args(_args(tmp_path, "ppo", tensorboard=True))


def test_command_line_round_trip(tmp_path):
    args = _args(tmp_path, "ppo")
    again = tr.parse_args(shlex.split(tr.command_line(args))[3:])
    assert again == args


def test_reward_shaping_adds_squared_error_and_scales():
    from agents.envs import make_sb3_env

    plain = make_sb3_env("SphereRoll-v1", "step", 2, monitor=False, control_dt=0.1)
    shaped = agent_envs.VecRewardScale(
        make_sb3_env("SphereRoll-v1", "step", 2, monitor=False, control_dt=0.1),
        scale=3.0,
        squared_error_weight=50.0,
        control_dt=0.1,
    )
    for env in (plain, shaped):
        env.seed(0)
        env.reset()
    act = np.full((2, 2), 0.3, np.float32)
    _, r0, _, infos = plain.step(act)
    _, r1, _, _ = shaped.step(act)
    err = np.array([i["tracking_error"] for i in infos])
    assert np.all(err > 0.05)
    np.testing.assert_allclose(r1, 3.0 * (r0 - 0.1 * 50.0 * err**2), rtol=1e-5)


def test_reward_shaping_penalizes_the_axle_tilt_beyond_its_free_range():
    """Against the tilt MuJoCo reports: the 3D robot tilted by sideways rolling."""
    pytest.importorskip("mujoco")
    from agents.envs import make_sb3_env

    kwargs = dict(monitor=False, control_dt=0.1, physics_dt=0.005)
    plain = make_sb3_env("SphereRoll3D-v2", "step", 2, **kwargs)
    shaped = agent_envs.VecRewardScale(
        make_sb3_env("SphereRoll3D-v2", "step", 2, **kwargs),
        control_dt=0.1,
        tilt_weight=2.0,
        tilt_free=0.1,
    )
    for env in (plain, shaped):
        env.seed(0)
        env.reset()
    act = np.array([[0.0, 0.6], [0.0, -0.6]], np.float32)  # roll sideways: the axle tilts
    for _ in range(8):
        _, r0, _, infos = plain.step(act)
        _, r1, _, _ = shaped.step(act)
    tilt = np.abs([i["axle_tilt"] for i in infos])
    assert np.all(tilt > 0.15)
    np.testing.assert_allclose(r1, r0 - 0.1 * 2.0 * (tilt - 0.1), rtol=1e-5)


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--env", "SphereRoll3D-v0"], "env must be one of"),
        (["--control-dt", "0.0155"], "control_dt must be a whole multiple"),
        (["--hyperparams", "lerning_rate=1e-3"], "unknown ['lerning_rate']"),
        (["--resume"], "resume needs a checkpoint"),
    ],
)
def test_bad_arguments_are_one_line_errors_before_anything_is_written(
    tmp_path, capsys, extra, message
):
    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        tr.main(["--algo", "ppo", "--out", str(out), *extra])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("python -m agents.train: error:")
    assert not out.exists()  # no run folder left behind


def test_an_existing_run_is_not_overwritten_unless_asked(tmp_path):
    args = _args(tmp_path, "ppo", eval_freq=0, checkpoint_freq=0)
    tr.train(args)
    with pytest.raises(ValueError, match="holds a run already"):
        tr.check_args(args)
    tr.check_args(dataclasses.replace(args, overwrite=True))


def test_env_kwargs_reach_the_training_and_evaluation_envs(tmp_path):
    args = _args(tmp_path, "ppo", checkpoint_freq=0, env_kwargs=["episode_time:0.6"])
    tr.train(args)
    lengths = np.load(tmp_path / "run" / "evaluations.npz")["ep_lengths"]
    assert np.all(lengths == 4)  # ceil(0.6 s / 0.15 s) steps, not the default 10-20 s
    for bad, message in (
        (["task:line"], "use --task"),
        (["novalue"], "key:value"),
        (["masss:3"], "unknown env argument"),
    ):
        with pytest.raises(ValueError, match=message):
            tr.check_args(_args(tmp_path, "ppo", "other", env_kwargs=bad))


def test_timesteps_round_up_to_whole_batches_and_say_so(capsys):
    assert tr.whole_batches(5000, 64, "ppo", {"n_steps": 128}) == 8192
    assert "rounded up to 8192: whole batches of 8192 steps" in capsys.readouterr().err
    assert tr.whole_batches(8192, 64, "ppo", {"n_steps": 128}) == 8192
    assert capsys.readouterr().err == ""
    assert tr.whole_batches(1000, 6, "sac", {"n_steps": 5}) == 1002  # SAC's n_steps: returns


def test_init_from_a_shipped_agent_starts_as_that_agent(tmp_path):
    """--init-from copies the actor and frozen observation statistics: during the critic's
    warm-up the model acts exactly as the shipped agent; afterwards the actor trains."""
    import gymnasium as gym

    import sphere_env  # noqa: F401
    from agents import load_pretrained
    from agents.shipped import PRETRAINED_DIR, policy_from_sb3

    source = PRETRAINED_DIR / "ppo_SphereRoll-v1_dt0.1.pt"
    agent = load_pretrained("ppo", "SphereRoll-v1", 0.1)
    arch = ["policy_kwargs.net_arch={pi: [64, 64], vf: [16]}", "n_steps=32", "batch_size=48"]
    common = dict(control_dt=0.1, hyperparams=arch, eval_freq=0, checkpoint_freq=0)
    args = _args(tmp_path, "ppo", init_from=str(source), critic_warmup=10_000, **common)
    tr.train(args)
    model = PPO.load(str(tmp_path / "run" / "final_model.zip"), device="cpu")
    import pickle

    with open(tmp_path / "run" / "final_vecnormalize.pkl", "rb") as fh:
        vecnorm = pickle.load(fh)
    copied = policy_from_sb3(model, vecnorm, env_id="SphereRoll-v1", control_dt=0.1)
    env = gym.make("SphereRoll-v1", task="circle", control_dt=0.1)
    obs = np.array([env.reset(seed=s)[0] for s in range(5)])
    np.testing.assert_allclose(copied.predict(obs)[0], agent.predict(obs)[0], atol=1e-6)
    # without a warm-up the same run moves the actor
    args = _args(tmp_path, "ppo", name="moved", init_from=str(source), **common)
    tr.train(args)
    moved = PPO.load(str(tmp_path / "moved" / "final_model.zip"), device="cpu")
    with open(tmp_path / "moved" / "final_vecnormalize.pkl", "rb") as fh:
        moved = policy_from_sb3(moved, pickle.load(fh), env_id="SphereRoll-v1", control_dt=0.1)
    assert np.abs(moved.predict(obs)[0] - agent.predict(obs)[0]).max() > 1e-4
    with pytest.raises(ValueError, match="init_from"):
        tr.check_args(_args(tmp_path, "sac", name="x", init_from=str(source)))


def test_training_tasks_come_from_seeds_disjoint_from_the_evaluation_seeds(tmp_path):
    """Sub-env i of a run with seed s starts on the task of env reset seed 1_000_000 + s + i
    (independent reference: the native vector env reset with those seeds)."""
    import gymnasium as gym

    first = {}

    class FirstObservations(BaseCallback):
        def _on_training_start(self):
            first["obs"] = self.model.get_vec_normalize_env().get_original_obs().copy()

        def _on_step(self):
            return True

    n_envs, seed = 6, 3
    tr.train(
        _args(tmp_path, "ppo", n_envs=n_envs, seed=seed, timesteps=192, eval_freq=0),
        callbacks=[FirstObservations()],
    )
    offset = tr.TRAIN_SEED_OFFSET
    assert offset >= 1_000_000  # far above the benchmark's 0-9 and the evaluation's 10_000+
    for k, task in enumerate(("step", "line", "circle")):  # two sub-envs per task
        venv = gym.make_vec("SphereRoll-v1", num_envs=2, task=task, control_dt=0.15)
        expected, _ = venv.reset(seed=[offset + seed + 2 * k, offset + seed + 2 * k + 1])
        np.testing.assert_allclose(first["obs"][2 * k : 2 * k + 2], expected, rtol=1e-6)
        benchmark, _ = venv.reset(seed=[seed + 2 * k, seed + 2 * k + 1])
        assert not np.allclose(first["obs"][2 * k : 2 * k + 2], benchmark)


def test_a_run_writes_nothing_into_the_temp_dir(tmp_path, monkeypatch):
    """SB3's default logger makes an empty ``SB3-<date>`` folder in the temp dir at every
    ``learn()``; a run without TensorBoard logs only into its ``--out`` (torch may still keep
    its own cache folder there)."""
    import tempfile

    temp = tmp_path / "temp"
    temp.mkdir()
    monkeypatch.setattr(tempfile, "tempdir", str(temp))
    monkeypatch.delenv("SB3_LOGDIR", raising=False)
    tr.train(_args(tmp_path, "ppo", timesteps=96, eval_freq=0, checkpoint_freq=0))
    assert [p.name for p in temp.iterdir() if p.name.startswith("SB3-")] == []
    assert (tmp_path / "run" / "final_model.zip").exists()


def test_sbx_algorithms_read_the_settings_of_the_algorithm_they_reimplement(tmp_path):
    pytest.importorskip("sbx")
    import flax.linen

    runs = {a: _args(tmp_path, a, hyperparams=[]) for a in ("tqc", "sbx_tqc")}
    (hp_torch, _, kw_torch), (hp_jax, _, kw_jax) = (arguments.hyperparams_of(runs[a]) for a in runs)
    assert hp_jax == hp_torch  # agents/hyperparams/tqc.yml for both
    assert kw_torch["policy_kwargs"].pop("activation_fn") is torch.nn.ReLU
    assert kw_jax["policy_kwargs"].pop("activation_fn") is flax.linen.relu  # a flax function
    assert kw_jax == kw_torch


def test_sbx_algorithms_without_sbx_say_what_to_install(monkeypatch):
    monkeypatch.setitem(__import__("sys").modules, "sbx", None)  # import sbx raises ImportError
    with pytest.raises(ValueError, match=r"algo 'sbx_tqc' needs SBX: pip install -e '\.\[sbx\]'"):
        algorithm("sbx_tqc")
    with pytest.raises(ValueError, match="algo must be one of"):
        algorithm("crossq")


def test_a_cubic_action_curve_trains_and_exports_the_map_it_trained_with(tmp_path):
    """A SAC run with ``action_scale`` 0.4 and ``action_curve`` cubic: the exported agent acts
    as stable-baselines3's deterministic action ``u`` mapped to ``0.4 u + 0.6 u**3``."""
    import pickle

    from agents.shipped import export_run, load_policy

    hp = [*TINY["sac"], "action_scale=0.4", "action_curve=cubic"]
    tr.train(_args(tmp_path, "sac", hyperparams=hp))
    path = export_run(tmp_path / "run", tmp_path / "export", which="final", evaluation={})
    policy = load_policy(path)
    assert (policy.action_scale, policy.action_curve) == (0.4, "cubic")
    model = algorithm("sac").load(str(tmp_path / "run" / "final_model.zip"), device="cpu")
    with open(tmp_path / "run" / "final_vecnormalize.pkl", "rb") as fh:  # TINY normalizes
        vecnorm = pickle.load(fh)
    obs = np.random.default_rng(0).normal(0.0, 0.3, size=(64, 14)).astype(np.float32)
    u, _ = model.predict(vecnorm.normalize_obs(obs), deterministic=True)
    np.testing.assert_allclose(policy.predict(obs)[0], 0.4 * u + 0.6 * u**3, atol=1e-5)
    assert np.abs(u).max() > 0.1  # the map's cubic term matters on these actions
