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
from agents.shipped import export_policy, policy_from_sb3  # noqa: E402
from studies import benchmark as bm  # noqa: E402
from studies.common import episodes  # noqa: E402
from studies.common.policies import make_policy  # noqa: E402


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
    assert policies == {
        "CT-paper",
        "CT-tuned",
        "FuzzyPD",
        "LQR",
        "LQR-tuned",
        "MPC",
        "LQR-circle",
        "PPO",
    }  # no SAC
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
    # the reference is never the LQR tuned on the paper circle itself
    assert best["best_classical"] in {"LQR-tuned", "MPC"} and best["best_learned"] == "PPO"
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
    policy = make_policy("LQR", "SphereRoll-v1", 0.15)
    vec = episodes.run_vector("SphereRoll-v1", 0.15, "circle", [4, 5], policy, {})
    single = episodes.run_single("SphereRoll-v1", 0.15, "circle", [4, 5], policy, {})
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
    m = episodes.episode_metrics(rec, "step")
    assert m["overshoot"] == 0 and m["settling_time"] == pytest.approx(t[3])
    assert m["rms_error"] == pytest.approx(0.2 * np.sqrt(3 / 11))


def test_bad_config_raises():
    with pytest.raises(ValueError, match="tasks must be drawn from"):
        bm.check_config(dataclasses.replace(bm.QUICK, tasks=("spiral",)))
    with pytest.raises(ValueError, match="policies"):
        bm.check_config(dataclasses.replace(bm.QUICK, policies=("iLQR",)))
    with pytest.raises(ValueError, match="control_dts"):
        bm.check_config(dataclasses.replace(bm.QUICK, control_dts=(0.0,)))


def test_seed_study_over_training_seeds(tmp_path):
    """Two "training seeds" of one agent (the same weights): the study finds both, and its
    paper-circle RMS is the exporter's single-env evaluation of that agent."""
    import shutil

    from agents import load_pretrained
    from agents.shipped import PRETRAINED_DIR, paper_circle_rms, training_seeds

    stem = "ppo_SphereRoll-v1_dt0.1"
    other = tmp_path / "seeds" / "seed7"
    other.mkdir(parents=True)
    for suffix in (".pt", ".json"):
        shutil.copy(PRETRAINED_DIR / f"{stem}{suffix}", tmp_path)
    shutil.copy(PRETRAINED_DIR / f"{stem}.pt", other)
    meta = json.loads((PRETRAINED_DIR / f"{stem}.json").read_text())
    meta["training"]["seed"] = 7
    (other / f"{stem}.json").write_text(json.dumps(meta))
    found = training_seeds("ppo", "SphereRoll-v1", 0.1, tmp_path)
    assert [s for s, _ in found] == [0, 7]  # the shipped agent first
    assert training_seeds("sac", "SphereRoll-v1", 0.1, tmp_path) == []  # nothing shipped

    bm.main(
        ["--quick", "--out", str(tmp_path / "out"), "--pretrained-dir", str(tmp_path),
         "--no-progress", "--no-plots", "--no-robustness", "--seed-episodes", "3"]
    )  # fmt: skip
    doc = json.loads((tmp_path / "out" / "seeds.json").read_text())
    by_task = {s["task"]: s for s in doc["summary"]}
    assert set(by_task) == {"step", "paper_circle"}
    step = by_task["step"]
    assert step["training_seeds"] == [0, 7] and step["runs"] == 6 and step["std"] == 0.0
    expected = paper_circle_rms(load_pretrained("ppo", directory=tmp_path))["paper_circle_rms_m"]
    circle = by_task["paper_circle"]
    assert circle["per_seed_rms"] == pytest.approx([expected] * 2, rel=1e-9)
    assert circle["iqm"] == pytest.approx(expected, rel=1e-9)
    assert circle["LQR_iqm"] > 0 and circle["LQR-tuned_iqm"] < circle["LQR_iqm"]
    assert "0*:" in (tmp_path / "out" / "seeds.md").read_text()


def test_iqm_and_its_bootstrap_interval():
    from studies.benchmark.seeds import iqm, iqm_interval

    values = np.array([9.0, 1.0, 3.0, 2.0, 8.0, 4.0, 7.0, 5.0])
    assert iqm(values) == pytest.approx(np.mean([3.0, 4.0, 5.0, 7.0]))  # middle half of 8
    # The interval against a plain numpy percentile bootstrap of the same statistic.
    rng = np.random.default_rng(1)
    data = rng.lognormal(size=40)
    resampled = data[rng.integers(0, len(data), size=(20000, len(data)))]
    middle = np.sort(resampled, axis=1)[:, 10:30].mean(axis=1)
    low, high = np.percentile(middle, [2.5, 97.5])
    got_low, got_high = iqm_interval(data)
    assert got_low == pytest.approx(low, rel=0.05) and got_high == pytest.approx(high, rel=0.05)
    assert got_low < iqm(data) < got_high


@pytest.mark.parametrize(
    "argv, message",
    [
        (["--control-dts", "0.0155"], "control_dt must be a whole multiple"),
        (["--seeds", "-1"], "seeds must be integers >= 0"),
        (["--envs", "SphereRoll-v9"], "envs must be drawn from"),
    ],
)
def test_bad_arguments_are_one_line_errors(tmp_path, capsys, argv, message):
    with pytest.raises(SystemExit) as exc:
        bm.main([*argv, "--out", str(tmp_path / "out"), "--no-progress"])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert not (tmp_path / "out").exists()


def test_the_robustness_grid_follows_the_nominal_one(tmp_path):
    out = tmp_path / "out"
    argv = ["--envs", "SphereRoll-v1", "--control-dts", "0.15", "--tasks", "step"]
    bm.main([*argv, "--policies", "LQR", "--seeds", "0", "--out", str(out), "--no-plots",
             "--no-progress", "--seed-episodes", "0"])  # fmt: skip
    rows = json.loads((out / "results.json").read_text())["rows"]
    assert {(r["env"], r["control_dt"], r["task"]) for r in rows} == {
        ("SphereRoll-v1", 0.15, "step")
    }
    assert {r["condition"] for r in rows} == {"nominal", "mass+20%", "mass-20%", "disturbance",
                                              "obs_noise", "randomized"}  # fmt: skip


def test_benchmarking_ones_own_policy(tmp_path, monkeypatch, capsys):
    (tmp_path / "my_controllers.py").write_text(
        "from baselines import LQR\n\n"
        "def make(env_id, control_dt):\n"
        "    return LQR(control_dt) if env_id == 'SphereRoll-v1' else None\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "out"
    grid = ["--envs", "SphereRoll-v1", "--control-dts", "0.1", "--tasks", "paper_circle"]
    bm.main([*grid, "--policies", "LQR", "--policy", "mine=my_controllers:make",
             "--seeds", "0", "--no-robustness", "--no-progress", "--seed-episodes", "0",
             "--out", str(out)])  # fmt: skip
    rows = json.loads((out / "results.json").read_text())["rows"]
    rms = {r["policy"]: r["rms_error"] for r in rows}
    assert set(rms) == {"LQR", "mine"} and rms["mine"] == rms["LQR"]  # the same controller
    assert "mine" in (out / "paper_circle_table.md").read_text()
    for bad, message in (
        ("mine=nomodule:make", "cannot be imported"),
        ("mine=my_controllers:nothing", "no callable"),
        ("LQR=my_controllers:make", "must differ from the built-in"),
    ):
        with pytest.raises(SystemExit):
            bm.main(["--quick", "--policy", bad, "--out", str(tmp_path / "bad")])
        assert message in capsys.readouterr().err


GRID = ["--envs", "SphereRoll-v1", "SphereRoll3D-v1", "--control-dts", "0.1", "--tasks", "step",
        "paper_circle", "--policies", "LQR", "PPO", "--seeds", "0", "1", "--no-plots",
        "--no-progress", "--seed-episodes", "0", "--no-robustness"]  # fmt: skip


def _grid(tmp_path, name, *extra):
    out = tmp_path / name
    bm.main([*GRID, "--out", str(out), *extra])
    return (out / "results.csv").read_bytes()


@pytest.mark.slow
def test_jobs_give_the_same_file_as_one_process(tmp_path):
    """Decoupled and 3D envs on two worker processes: results.csv byte for byte that of one."""
    pytest.importorskip("mujoco")
    one = _grid(tmp_path, "one", "--jobs", "1")
    assert b"SphereRoll3D-v1" in one and b"SphereRoll-v1" in one
    assert _grid(tmp_path, "two", "--jobs", "2") == one


@pytest.mark.slow
def test_a_dask_cluster_gives_the_same_file(tmp_path):
    """A distributed.LocalCluster with two worker processes, through --scheduler."""
    pytest.importorskip("mujoco")
    distributed = pytest.importorskip("distributed")
    one = _grid(tmp_path, "one", "--jobs", "1")
    with distributed.LocalCluster(
        n_workers=2, threads_per_worker=1, processes=True, dashboard_address=None
    ) as cluster:
        assert _grid(tmp_path, "dask", "--scheduler", cluster.scheduler_address) == one


def test_a_policy_given_as_module_and_factory_names_its_row(tmp_path, monkeypatch):
    (tmp_path / "mypolicy.py").write_text(
        "from baselines import LQR\n\ndef make(env_id, control_dt):\n    return LQR(control_dt)\n"
    )
    monkeypatch.syspath_prepend(str(tmp_path))
    out = tmp_path / "out"
    bm.main(["--envs", "SphereRoll-v1", "--control-dts", "0.1", "--tasks", "step",
             "--policies", "LQR", "--policy", "mypolicy:make", "--seeds", "0", "--no-plots",
             "--no-robustness", "--no-progress", "--seed-episodes", "0", "--jobs", "1",
             "--out", str(out)])  # fmt: skip
    with open(out / "results.csv") as handle:
        rows = list(csv.DictReader(handle))
    rms = {r["policy"]: r["rms_error"] for r in rows}
    assert set(rms) == {"LQR", "mypolicy:make"} and rms["mypolicy:make"] == rms["LQR"]
    for bad in ("mypolicy", "=mypolicy:make", "--jobs=0"):
        with pytest.raises(SystemExit):
            flag = [] if bad.startswith("--") else ["--policy"]
            bm.main(["--quick", *flag, bad, "--out", str(tmp_path / "bad")])


def test_every_built_in_policy_has_its_own_plot_color():
    from matplotlib.colors import to_hex

    from studies.benchmark.plots import POLICY_COLORS
    from studies.common.policies import POLICIES

    assert set(POLICY_COLORS) == set(POLICIES)
    colors = [to_hex(c) for c in POLICY_COLORS.values()]
    assert len(set(colors)) == len(colors), colors


def test_each_learned_family_is_its_own_algorithms_shipped_agent():
    """TQC-SBX is the shipped SBX TQC agent, not sb3-contrib's TQC of the same cell."""
    from agents.shipped import load_pretrained

    obs = np.random.default_rng(0).normal(0.0, 0.3, (32, 14)).astype(np.float32)
    for family, algo in (("TQC-SBX", "sbx_tqc"), ("TQC", "tqc"), ("SAC", "sac")):
        policy = make_policy(family, "SphereRoll-v0", 0.1)
        shipped = load_pretrained(algo, "SphereRoll-v0", 0.1)
        assert policy.algo == algo
        np.testing.assert_array_equal(policy.predict(obs)[0], shipped.predict(obs)[0])
    sbx_actions = make_policy("TQC-SBX", "SphereRoll-v0", 0.1).predict(obs)[0]
    assert not np.allclose(sbx_actions, make_policy("TQC", "SphereRoll-v0", 0.1).predict(obs)[0])
    # no SBX agent for this cell: the family has no member there
    assert make_policy("TQC-SBX", "SphereRoll-v1", 0.1) is None


def test_a_users_policy_gets_a_color_no_built_in_one_has():
    from matplotlib.colors import to_hex

    from studies.benchmark.plots import POLICY_COLORS, _color

    built_in = {to_hex(c) for c in POLICY_COLORS.values()}
    names = ["my_policy", "module:Controller", "x"]
    assert all(to_hex(_color(n)) not in built_in for n in names)
    assert _color("my_policy") == _color("my_policy")  # the same in every call
