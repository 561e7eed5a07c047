"""Speed of SphereRoll3D-v0 against raw MuJoCo stepping, measured in the same run.

    python scripts/bench_robot3d.py [--seconds 0.5] [--rounds 11]

One env step at ``control_dt=0.01`` simulates 10 MuJoCo steps of 1 ms (RK4). The script
times, in alternating rounds on the same compiled model (robot rolling and turning):

- ``env``: ``gym.make("SphereRoll3D-v0", control_dt=0.01)`` (with gym.make's default
  wrappers), a constant action, resetting when the episode ends;
- ``raw loop``: ``mujoco.mj_step(model, data)`` called 10 times from Python per control step;
- ``raw nstep``: ``mujoco.mj_step(model, data, 10)`` once per control step;

and prints control steps per second (simulated-time equivalent) of each and the ratios
env / raw (median over rounds), as a Markdown table.

    python scripts/bench_robot3d.py --vector [--num-envs 16] [--control-dt 0.1]
        [--physics-dt 0.005]

times the vector env instead: ``gym.make_vec("SphereRoll3D-v1", num_envs=N)`` (MuJoCo's
integration on the CPU's cores) against the same N single envs stepped one after the other in
the same process, alternating rounds, random actions in [-0.2, 0.2], and prints env-steps per
second of both and their ratio (median over rounds; aim: >= 1.7 on 2 cores).

    python scripts/bench_robot3d.py --accuracy

measures what a longer MuJoCo step costs in accuracy, against RK4 at 1 ms: the LQR's torques
on the paper circle (0.1 s control period, recorded at 1 ms) replayed open loop at each
``physics_dt``, the largest position difference over the 20 s; and the path follower's ten
random steps at each ``physics_dt`` (largest difference of the final positions, MuJoCo
warnings), with the env-steps per second of one env.
"""

from __future__ import annotations

import argparse
import os
import statistics
import time
import warnings

import gymnasium as gym
import mujoco
import numpy as np

import sphere_env  # noqa: F401  (registers the envs)
from sphere_env.cli import HelpFormatter

CONTROL_DT = 0.01


def env_rate(env, action, seconds: float) -> float:
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            _, _, terminated, truncated, _ = env.step(action)
            if terminated or truncated:
                env.reset()
        steps += 100
    return steps / (time.perf_counter() - start)


def raw_rate(model, data, start_state, substeps: int, seconds: float, nstep: bool) -> float:
    qpos0, qvel0 = start_state
    data.ctrl[:] = (0.3, 0.05)
    steps, start = 0, time.perf_counter()
    while time.perf_counter() - start < seconds:
        for _ in range(100):
            if nstep:
                mujoco.mj_step(model, data, substeps)
            else:
                for _ in range(substeps):
                    mujoco.mj_step(model, data)
        steps += 100
        if data.time > 30.0:  # keep the robot in the same regime as the env's episodes
            data.qpos[:], data.qvel[:], data.time = qpos0, qvel0, 0.0
    return steps / (time.perf_counter() - start)


def vector_rates(args) -> None:
    """Vector env against its sub-envs stepped one by one, alternating rounds."""
    kwargs = {
        "task": "circle",
        "control_dt": args.control_dt,
        "physics_dt": args.physics_dt,
        "episode_time": 1e4,  # no resets inside a round
    }
    n = args.num_envs
    venv = gym.make_vec("SphereRoll3D-v1", num_envs=n, **kwargs)
    singles = [gym.make("SphereRoll3D-v1", **kwargs) for _ in range(n)]
    venv.reset(seed=0)
    for i, env in enumerate(singles):
        env.reset(seed=i)  # the same robots as the vector env's sub-envs
    rng = np.random.default_rng(0)
    vec_rates, single_rates = [], []
    for _ in range(args.rounds):
        actions = rng.uniform(-0.2, 0.2, (n, 2)).astype(np.float32)
        steps, start = 0, time.perf_counter()
        while time.perf_counter() - start < args.seconds:
            venv.step(actions)
            steps += n
        vec_rates.append(steps / (time.perf_counter() - start))
        steps, start = 0, time.perf_counter()
        while time.perf_counter() - start < args.seconds:
            for i, env in enumerate(singles):
                env.step(actions[i])
            steps += n
        single_rates.append(steps / (time.perf_counter() - start))
    ratio = statistics.median(v / s for v, s in zip(vec_rates, single_rates, strict=True))
    substeps = round(args.control_dt / args.physics_dt)
    print(
        f"MuJoCo {mujoco.__version__}, SphereRoll3D-v1, {n} envs, control_dt {args.control_dt} s, "
        f"physics_dt {args.physics_dt} s ({substeps} MuJoCo steps per env step), "
        f"{venv.unwrapped.threads} threads, {os.cpu_count()} CPUs, median of {args.rounds} rounds\n"
    )
    print("| what | env-steps/s |")
    print("|---|---|")
    print(f"| {n} single envs, one after the other | {statistics.median(single_rates):,.0f} |")
    print(f"| vector env, {n} sub-envs | {statistics.median(vec_rates):,.0f} |")
    print(f"\nratio vector / single: {ratio:.2f} (aim: >= 1.7 on 2 cores)")


def accuracy(physics_dts=(0.001, 0.002, 0.0025, 0.005, 0.01)) -> None:
    """Open-loop replay and closed-loop steps at several physics_dt against 1 ms."""
    from baselines import LQR, PathFollower3D
    from sphere_env.trajectories import PAPER_CIRCLE

    def replay(physics_dt, actions=None):
        env = gym.make("SphereRoll3D-v1", task=PAPER_CIRCLE, control_dt=0.1, physics_dt=physics_dt)
        policy, taken = LQR(0.1), []
        obs, info = env.reset(seed=0)
        path = [info["position"]]
        start = time.perf_counter()
        for k in range(env.unwrapped.max_steps):
            action = policy.predict(obs)[0] if actions is None else actions[k]
            taken.append(action)
            obs, *_, info = env.step(action)
            path.append(info["position"])
        rate = len(taken) / (time.perf_counter() - start)
        return np.array(path), np.array(taken), rate

    def steps(physics_dt):
        finals = []
        for seed in range(10):
            env = gym.make("SphereRoll3D-v1", task="step", control_dt=0.1, physics_dt=physics_dt)
            policy = PathFollower3D(0.1)
            obs, info = env.reset(seed=seed)
            state, start = None, np.array([True])
            for _ in range(env.unwrapped.max_steps):
                action, state = policy.predict(obs, state, start)
                start[:] = False
                obs, *_, info = env.step(action)
            finals.append((info["position"], info["mujoco_warnings"]))
        return finals

    reference, actions, _ = replay(0.001)
    reference_steps = steps(0.001)
    print(
        "| physics_dt (ms) | MuJoCo steps per 0.1 s | paper circle replay: max position "
        "difference (mm) | follower steps: max final difference (mm) | MuJoCo warnings | "
        "env-steps/s |"
    )
    print("|---|---|---|---|---|---|")
    for physics_dt in physics_dts:
        path, _, rate = replay(physics_dt, actions)
        finals = steps(physics_dt)
        diff = max(
            np.linalg.norm(a[0] - b[0]) for a, b in zip(finals, reference_steps, strict=True)
        )
        warned = sum(w for _, w in finals)
        print(
            f"| {physics_dt * 1e3:g} | {round(0.1 / physics_dt)} | "
            f"{np.abs(path - reference).max() * 1e3:.2g} | {diff * 1e3:.2g} | {warned} | "
            f"{rate:,.0f} |"
        )


def main() -> None:
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter, description=__doc__.split("\n")[0]
    )
    parser.add_argument("--seconds", type=float, default=0.5, help="time per measurement, s")
    parser.add_argument("--rounds", type=int, default=11, help="alternating rounds")
    parser.add_argument("--vector", action="store_true", help="time the vector env")
    parser.add_argument("--accuracy", action="store_true", help="physics_dt against 1 ms")
    parser.add_argument("--num-envs", type=int, default=16, help="with --vector")
    parser.add_argument("--control-dt", type=float, default=0.1, help="with --vector, s")
    parser.add_argument("--physics-dt", type=float, default=0.005, help="with --vector, s")
    args = parser.parse_args()
    warnings.simplefilter("ignore")
    if args.vector:
        vector_rates(args)
        return
    if args.accuracy:
        accuracy()
        return
    env = gym.make("SphereRoll3D-v0", control_dt=CONTROL_DT, task="circle", episode_time=30.0)
    env.reset(seed=0)
    action = np.array([0.12, 0.02], dtype=np.float32)
    for _ in range(200):  # warm-up (numba, caches)
        env.step(action)
    base = env.unwrapped
    model = base.mj_model
    data = mujoco.MjData(model)
    data.qpos[:], data.qvel[:] = base.mj_data.qpos, base.mj_data.qvel
    start_state = (data.qpos.copy(), data.qvel.copy())
    rates = {"env": [], "raw loop": [], "raw nstep": []}
    n = base.substeps
    for _ in range(args.rounds):
        rates["env"].append(env_rate(env, action, args.seconds))
        rates["raw loop"].append(raw_rate(model, data, start_state, n, args.seconds, False))
        rates["raw nstep"].append(raw_rate(model, data, start_state, n, args.seconds, True))
    ratio_loop = statistics.median(
        e / r for e, r in zip(rates["env"], rates["raw loop"], strict=True)
    )
    ratio_nstep = statistics.median(
        e / r for e, r in zip(rates["env"], rates["raw nstep"], strict=True)
    )
    med = {k: statistics.median(v) for k, v in rates.items()}
    print(
        f"MuJoCo {mujoco.__version__}, RK4, physics_dt 1 ms, control_dt {CONTROL_DT} s "
        f"({base.substeps} MuJoCo steps per env step), median of {args.rounds} rounds\n"
    )
    print("| what | control steps/s | MuJoCo steps/s |")
    print("|---|---|---|")
    for name, value in med.items():
        print(f"| {name} | {value:,.0f} | {value * base.substeps:,.0f} |")
    print(
        f"\nratio env / raw loop: {ratio_loop:.2f}; env / raw nstep: {ratio_nstep:.2f} "
        "(aim: >= 0.5)"
    )


if __name__ == "__main__":
    main()
