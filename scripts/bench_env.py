"""Speed of SphereRoll against references measured in the same run.

    python scripts/bench_env.py [--seconds 2]

Prints, as a Markdown table:
- single-env steps/s of gym.make("SphereRoll-v1", control_dt=0.01) (10 RK4 substeps a step)
  against gym.make("Pendulum-v1"), both through gym.make's default wrappers, zero actions;
- vector-env steps/s of gym.make_vec("SphereRoll-v1", num_envs=N, control_dt=0.01);
- the wall time of `import sphere_env` plus the first reset and step, in a fresh interpreter
  (compiled code cached by a warm-up run first).
"""

from __future__ import annotations

import argparse
import subprocess
import sys
import time
import warnings

import gymnasium as gym
import numpy as np

import sphere_env  # noqa: F401
from sphere_env.cli import HelpFormatter


def single_rate(env_id: str, seconds: float, **kwargs) -> float:
    env = gym.make(env_id, **kwargs)
    env.reset(seed=0)
    action = np.zeros(env.action_space.shape, dtype=np.float32)
    for _ in range(1000):  # warm-up
        env.step(action)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(1000):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        steps += 1000
    return steps / (time.perf_counter() - start)


def vector_rate(num_envs: int, seconds: float) -> float:
    env = gym.make_vec("SphereRoll-v1", num_envs=num_envs, control_dt=0.01, task="circle")
    env.reset(seed=0)
    rng = np.random.default_rng(0)
    actions = rng.uniform(-1, 1, (num_envs, 2))
    for _ in range(5):
        env.step(actions)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        env.step(actions)
        steps += 1
    return steps * num_envs / (time.perf_counter() - start)


STARTUP = (
    "import time; t = time.perf_counter(); import numpy as np; import gymnasium as gym; "
    "import sphere_env; e = gym.make('SphereRoll-v1'); e.reset(seed=0); e.step(np.zeros(2)); "
    "print(time.perf_counter() - t)"
)


def startup_time() -> float:
    subprocess.run([sys.executable, "-c", STARTUP], check=True, capture_output=True)  # warm cache
    runs = [
        float(
            subprocess.run(
                [sys.executable, "-c", STARTUP], check=True, capture_output=True, text=True
            ).stdout
        )
        for _ in range(3)
    ]
    return min(runs)


def main() -> None:
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, description=__doc__.split("\n")[0]
    )
    parser.add_argument("--seconds", type=float, default=2.0, help="time per measurement")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    pend = single_rate("Pendulum-v1", args.seconds)
    ours = single_rate("SphereRoll-v1", args.seconds, control_dt=0.01)
    print("| measurement | value |")
    print("|---|---|")
    print(f"| Pendulum-v1 single env, steps/s | {pend:,.0f} |")
    print(f"| SphereRoll-v1 single env (control_dt 0.01, 10 RK4 substeps), steps/s | {ours:,.0f} |")
    print(f"| ratio SphereRoll-v1 / Pendulum-v1 (target >= 1) | {ours / pend:.2f} |")
    for n in (256, 1024, 4096):
        rate = vector_rate(n, args.seconds)
        print(f"| SphereRoll-v1 vector env, num_envs={n}, env-steps/s | {rate:,.0f} |")
    print(f"| import sphere_env + make + reset + first step (cached), s | {startup_time():.2f} |")


if __name__ == "__main__":
    main()
