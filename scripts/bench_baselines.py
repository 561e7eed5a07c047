"""Speed of the classical policies, against scikit-fuzzy measured in the same run.

    python scripts/bench_baselines.py

Aims: FuzzyPD at least 100,000 fuzzy evaluations/s batched, one ``predict``
within 50 us. scikit-fuzzy's ControlSystemSimulation on the same rule base is the reference.
"""

from __future__ import annotations

import time

import numpy as np

from baselines import LQR, ComputedTorquePD, FuzzyPD
from baselines.fuzzy import LABELS, PEAKS, rule_table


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


def main() -> None:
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


if __name__ == "__main__":
    main()
