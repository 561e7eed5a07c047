"""Update speed of the off-policy learners: ``python scripts/bench_learners.py``.

Trains SB3's SAC, sb3-contrib's TQC and SBX's SAC and TQC with the same settings (a tuned SAC
file, default SphereRoll-v0's at 0.1 s: 6 envs, 3 gradient steps per env step, batch 256,
[128, 128] networks), one after another in the same session: first past ``learning_starts``
and a short warm-up (SBX compiles its updates there), then ``--steps`` env steps timed. It
reports gradient updates per second of wall time and of CPU time (all threads of the
process: torch runs one thread, as agents.train does; JAX uses its own thread pool), each
against SB3's SAC measured in the same run. Writes a markdown table to ``--out`` (default
``docs/speed/learners.md``). Needs the ``sbx`` and ``recurrent`` extras.
"""

from __future__ import annotations

import argparse
import os
import platform
import time
from pathlib import Path

import torch

from agents.arguments import Args, hyperparams_of
from agents.train import build_env, make_model, quiet_logger
from studies.common.reports import markdown_grid

ALGOS = ("sac", "tqc", "sbx_sac", "sbx_tqc")
NAMES = {
    "sac": "SAC (stable-baselines3)",
    "tqc": "TQC (sb3-contrib)",
    "sbx_sac": "SAC (SBX)",
    "sbx_tqc": "TQC (SBX)",
}
SETTINGS = "agents/hyperparams/tuned/sac_SphereRoll-v0_dt0.1.yml"


def measure(algo: str, settings: str, env_id: str, control_dt: float, steps: int) -> dict:
    """Gradient updates per second (wall, CPU) of ``steps`` env steps after the warm-up."""
    args = Args(algo=algo, env=env_id, control_dt=control_dt, hyperparams_file=settings)
    _, own, kwargs = hyperparams_of(args)
    n_envs = int(own.get("n_envs", 1))
    env = build_env(args, own, n_envs, kwargs["gamma"], training=True)
    model, env, _ = make_model(args, own, kwargs, env)  # as agents.train builds it, seed 0
    quiet_logger(model, args)
    model.learn(int(kwargs["learning_starts"]) + 100 * n_envs)  # random steps, then compiling
    wall, cpu = time.perf_counter(), time.process_time()
    model.learn(steps, reset_num_timesteps=False)
    wall, cpu = time.perf_counter() - wall, time.process_time() - cpu
    updates = steps // n_envs * int(kwargs["gradient_steps"])
    env.close()
    return {"algo": algo, "updates": updates, "wall_s": wall, "cpu_s": cpu}


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    parser.add_argument("--out", default="docs/speed/learners.md", help="markdown table to write")
    parser.add_argument("--steps", type=int, default=12_000, help="timed env steps per learner")
    parser.add_argument("--settings", default=SETTINGS, help="hyperparameter file of every run")
    parser.add_argument("--env", default="SphereRoll-v0", help="env id (an entry of the file)")
    parser.add_argument("--control-dt", type=float, default=0.1, help="control period, s")
    ns = parser.parse_args(argv)
    if ns.steps < 1:
        parser.error(f"steps must be an integer >= 1, got {ns.steps}")
    torch.set_num_threads(1)
    rows = []
    for algo in ALGOS:
        row = measure(algo, ns.settings, ns.env, ns.control_dt, ns.steps)
        rows.append(row)
        wall, cpu = row["wall_s"], row["cpu_s"]
        print(f"{algo}: {row['updates']} updates in {wall:.1f} s ({cpu:.1f} s CPU)")
    ref = rows[0]
    cores = len(os.sched_getaffinity(0)) if hasattr(os, "sched_getaffinity") else os.cpu_count()
    lines = [
        "# Update speed of the off-policy learners",
        "",
        f"Written by `python scripts/bench_learners.py` on a {cores}-core {platform.machine()} "
        f"machine: {ns.env} at {ns.control_dt:g} s with `{ns.settings}` for every learner, "
        f"{ns.steps} env steps timed after the warm-up, one learner after another in the same "
        "session. CPU time counts every thread of the process.",
        "",
        markdown_grid(
            [
                "learner",
                "updates/s (wall)",
                "against SB3's SAC",
                "updates per CPU second",
                "against SB3's SAC",
            ],
            (
                [
                    NAMES[r["algo"]],
                    f"{r['updates'] / r['wall_s']:.0f}",
                    f"{ref['wall_s'] / r['wall_s']:.2f}x",
                    f"{r['updates'] / r['cpu_s']:.0f}",
                    f"{ref['cpu_s'] / r['cpu_s']:.2f}x",
                ]
                for r in rows
            ),
        ),
    ]
    Path(ns.out).parent.mkdir(parents=True, exist_ok=True)
    Path(ns.out).write_text("\n".join(lines) + "\n")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
