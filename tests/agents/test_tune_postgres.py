"""agents.tune on a real PostgreSQL server: workers that start at once on a fresh database.

The server is a private one that ``pgserver`` starts from its own binaries, without root,
for this module; every test gets a fresh database on it.
"""

from __future__ import annotations

import os
import subprocess
import sys
import threading
import time
import uuid
from pathlib import Path

import pytest

optuna = pytest.importorskip("optuna")
pytest.importorskip("stable_baselines3")
pytest.importorskip("psycopg")
pgserver = pytest.importorskip("pgserver")

from agents.hyperparameters import load_hyperparams, resolve_hyperparams  # noqa: E402
from agents.storage import database_url, make_storage  # noqa: E402
from agents.tune import main  # noqa: E402

ROOT = Path(__file__).resolve().parents[2]
# A tiny PPO (as in test_tune.py): 4 envs x 64 steps per rollout, two evaluations per trial.
TINY = [
    "--algo", "ppo", "--timesteps", "1024", "--n-envs", "4", "--eval-freq", "512",
    "--eval-episodes", "2", "--startup-trials", "1",
    "--hyperparams", "n_steps=64", "batch_size=128", "n_epochs=1",
]  # fmt: skip
# A worker that imports agents.tune, says it is ready, and runs main() once told to go, so that
# all workers open the storage at the same moment (the imports take seconds, unevenly).
WORKER = """\
import sys, time
from pathlib import Path
from agents.tune import main
ready, go = Path(sys.argv[1]), Path(sys.argv[2])
ready.touch()
while not go.exists():
    time.sleep(0.002)
sys.exit(main(sys.argv[3:]))
"""


@pytest.fixture(scope="module")
def server(tmp_path_factory):
    """A PostgreSQL server of this module's own, deleted afterwards."""
    srv = pgserver.get_server(tmp_path_factory.mktemp("postgres") / "data", cleanup_mode="delete")
    yield srv
    srv.cleanup()


@pytest.fixture
def database(server) -> str:
    """The ``postgresql://`` URL of a fresh, empty database (no Optuna tables yet)."""
    name = f"tune_{uuid.uuid4().hex[:12]}"
    server.psql(f"CREATE DATABASE {name};")
    url = server.get_uri(name)
    assert url.startswith("postgresql://")  # the plain form, read as psycopg 3
    return url


def start_together(commands: list[list[str]], tmp_path: Path) -> list[subprocess.Popen]:
    """Start ``WORKER`` processes and release them together once all have imported."""
    env = dict(os.environ, PYTHONPATH=str(ROOT))
    go = tmp_path / "go"
    ready = [tmp_path / f"ready_{i}" for i in range(len(commands))]
    procs = [
        subprocess.Popen(
            [sys.executable, "-c", WORKER, str(r), str(go), *cmd],
            cwd=tmp_path,
            env=env,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
        )
        for r, cmd in zip(ready, commands, strict=True)
    ]
    deadline = time.monotonic() + 300
    while not all(r.exists() for r in ready):
        assert all(p.poll() is None for p in procs), [p.communicate()[1] for p in procs]
        assert time.monotonic() < deadline, "workers did not import agents.tune in 300 s"
        time.sleep(0.05)
    go.touch()
    return procs


@pytest.mark.slow
def test_two_workers_start_at_once_on_a_fresh_database(database, tmp_path):
    out = tmp_path / "runs"
    worker = [
        *TINY, "--trials", "2", "--storage", database, "--study-name", "pg", "--out", str(out),
    ]  # fmt: skip
    procs = start_together([worker, worker], tmp_path)
    for proc in procs:
        _, err = proc.communicate(timeout=600)
        assert proc.returncode == 0, err  # before the lock, one died creating the tables

    study = optuna.load_study(study_name="pg", storage=make_storage(database))
    assert len(optuna.get_all_study_names(make_storage(database))) == 1
    trials = study.trials
    assert len(trials) == 4  # each worker ran its 2 trials: none lost
    assert sorted(t.number for t in trials) == list(range(4))  # none twice
    finished = {optuna.trial.TrialState.COMPLETE, optuna.trial.TrialState.PRUNED}
    assert all(t.state in finished for t in trials)
    dirs = sorted(t.user_attrs["run_dir"] for t in trials)
    assert dirs == [str(out / "pg" / f"trial_{n:04d}") for n in range(4)]
    assert all((Path(d) / "run.json").exists() for d in dirs)
    names = sorted(p.name for p in (out / "pg").iterdir())
    assert names == ["best_ppo.yml", *(f"trial_{n:04d}" for n in range(4))]  # no other trial
    assert study.user_attrs == {"algo": "ppo", "env": "SphereRoll-v1", "control_dt": 0.1}

    # The best file is a hyperparameter file of the study's best trial.
    hp = load_hyperparams("ppo", "SphereRoll-v1", out / "pg" / "best_ppo.yml")
    assert hp["n_envs"] == 4 and hp["n_steps"] == 64
    assert hp["gae_lambda"] == study.best_trial.params["gae_lambda"]
    resolve_hyperparams(hp, 0.1)


def test_storage_and_study_are_created_once_by_concurrent_workers(database):
    # Six threads, each with its own connections, create the storage and the study at once on
    # a fresh database: without the lock all but one failed with an IntegrityError.
    n = 6
    barrier = threading.Barrier(n)
    errors: list[Exception] = []

    def worker():
        barrier.wait()
        try:
            storage = make_storage(database)
            optuna.create_study(study_name="s", storage=storage, load_if_exists=True)
        except Exception as exc:  # reported below
            errors.append(exc)

    threads = [threading.Thread(target=worker) for _ in range(n)]
    for t in threads:
        t.start()
    for t in threads:
        t.join(timeout=120)
    assert not errors, errors
    assert optuna.get_all_study_names(make_storage(database)) == ["s"]


def test_plain_postgresql_urls_use_psycopg3():
    assert database_url("postgresql://u:p@h:5/db?x=/s") == "postgresql+psycopg://u:p@h:5/db?x=/s"
    assert database_url("postgresql+psycopg2://u@h/db") == "postgresql+psycopg2://u@h/db"
    assert database_url("sqlite:///t.db") == "sqlite:///t.db"


@pytest.mark.parametrize(
    "storage, message",
    [
        ("nosuchdb://u@h/db", "storage must be a database URL"),
        ("mysql+nosuchdriver://u:secret@h/db", "storage must be a database URL"),
        ("postgresql+psycopg2cffi://u:secret@h/db", "needs a database driver"),
    ],
)
def test_bad_storage_is_a_one_line_error(storage, message, tmp_path, capsys, monkeypatch):
    monkeypatch.chdir(tmp_path)
    with pytest.raises(SystemExit) as exc:
        main(["--algo", "ppo", "--storage", storage])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "secret" not in err
    assert err.strip().splitlines()[-1].startswith("python -m agents.tune: error: ")
    assert list(tmp_path.iterdir()) == []  # nothing written
