"""Speed of the classical policies, against scikit-fuzzy measured in the same run.

    python scripts/bench_baselines.py

Aims: FuzzyPD at least 100,000 fuzzy evaluations/s batched, one ``predict``
within 50 us. scikit-fuzzy's ControlSystemSimulation on the same rule base is the reference.
MPC: the time per ``predict`` along a closed-loop episode (so warm starts act as in use), one
observation and a batch of 16, against the control period and against the LQR in the same run.
"""

from __future__ import annotations

import argparse
import time

import gymnasium as gym
import numpy as np

import sphere_env  # noqa: F401
from baselines import LQR, MPC, ComputedTorquePD, FuzzyPD
from baselines.fuzzy import LABELS, PEAKS, rule_table
from sphere_env.cli import HelpFormatter


def best_of(fn, repeats: int = 5) -> float:
    times = []
    for _ in range(repeats):
        start = time.perf_counter()
        fn()
        times.append(time.perf_counter() - start)
    return min(times)


def observations(n: int) -> np.ndarray:
    rng = np.random.default_rng(7)
    obs = np.zeros((n, 14), dtype=np.float32)
    obs[:, :8] = rng.uniform(-0.5, 0.5, (n, 8))
    ang = rng.uniform(-1, 1, (n, 2))
    obs[:, [8, 10]], obs[:, [9, 11]] = np.sin(ang), np.cos(ang)
    return obs


def skfuzzy_seconds_per_eval(evals: int = 20) -> float | None:
    try:
        import skfuzzy as fuzz
        from skfuzzy import control as ctrl
    except ImportError:
        return None
    universe = np.linspace(-1, 1, 201)
    err, rate = ctrl.Antecedent(universe, "e"), ctrl.Antecedent(universe, "de")
    out = ctrl.Consequent(universe, "u", defuzzify_method="centroid")
    step = PEAKS[1] - PEAKS[0]
    for var in (err, rate, out):
        for label, peak in zip(LABELS, PEAKS, strict=True):
            var[label] = fuzz.trimf(universe, [peak - step, peak, peak + step])
    table = rule_table()
    rules = [
        ctrl.Rule(err[LABELS[i]] & rate[LABELS[j]], out[LABELS[table[i, j]]])
        for i in range(7)
        for j in range(7)
    ]
    sim = ctrl.ControlSystemSimulation(ctrl.ControlSystem(rules))
    rng = np.random.default_rng(0)

    def run():
        for _ in range(evals):
            sim.input["e"], sim.input["de"] = rng.uniform(-0.9, 0.9, 2)
            sim.compute()

    return best_of(run, 2) / evals


def episode_observations(control_dt: float, num_envs: int) -> np.ndarray:
    """Observations along closed-loop episodes on random circles, shape (steps, num_envs, 14)."""
    venv = gym.make_vec("SphereRoll-v1", num_envs=num_envs, task="circle", control_dt=control_dt)
    obs, _ = venv.reset(seed=0)
    policy, out = MPC(control_dt), [obs]
    for _ in range(300):
        obs, *_ = venv.step(policy.predict(obs)[0])
        out.append(obs)
    venv.close()
    return np.array(out)


def mpc_rows() -> None:
    for control_dt in (0.01, 0.1, 0.15):
        for num_envs in (1, 16):
            seq = episode_observations(control_dt, num_envs)
            seq = seq[:, 0] if num_envs == 1 else seq
            times = {}
            for name, policy in (("MPC", MPC(control_dt)), ("LQR", LQR(control_dt))):
                start = time.perf_counter()
                for obs in seq:
                    policy.predict(obs)
                times[name] = (time.perf_counter() - start) / len(seq)
            mpc = MPC(control_dt)
            what = "one observation" if num_envs == 1 else f"batch of {num_envs}"
            print(
                f"| MPC at {control_dt:g} s (horizon {mpc.horizon}), {what}: ms per predict "
                f"(share of the control period; x LQR) | {times['MPC'] * 1e3:.3f} "
                f"({times['MPC'] / control_dt:.2%}; {times['MPC'] / times['LQR']:.0f}x) |"
            )


def main(argv: list[str] | None = None) -> None:
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog="python scripts/bench_baselines.py",
        description=__doc__.split("\n\n")[0],
    )
    parser.parse_args(argv)
    batch = observations(100_000)
    print("| measurement | value |")
    print("|---|---|")
    fuzzy = FuzzyPD()
    seconds = best_of(lambda: fuzzy.predict(batch), 3)
    print(
        f"| FuzzyPD batched, fuzzy evaluations/s (2 per observation; target >= 100,000) "
        f"| {2 * len(batch) / seconds:,.0f} |"
    )
    one = batch[0]
    for name, policy in (
        ("ComputedTorquePD", ComputedTorquePD()),
        ("FuzzyPD", fuzzy),
        ("LQR", LQR(control_dt=0.1)),
    ):
        per_call = best_of(lambda p=policy: [p.predict(one) for _ in range(1000)]) / 1000
        print(f"| {name} single predict, us (target <= 50) | {per_call * 1e6:.1f} |")
    ref = skfuzzy_seconds_per_eval()
    if ref is not None:
        print(f"| scikit-fuzzy one evaluation (reference), us | {ref * 1e6:,.0f} |")
        ours = best_of(lambda: [fuzzy.predict(one) for _ in range(1000)]) / 1000
        print(
            f"| FuzzyPD single predict speed-up over scikit-fuzzy (2 evaluations) | "
            f"{2 * ref / ours:,.0f}x |"
        )
    mpc_rows()


if __name__ == "__main__":
    main()
