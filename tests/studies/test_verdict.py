"""studies.benchmark.verdict: rliable's IQM and probability of improvement against direct
computations, and the held-out figure-eight against its derivatives."""

import numpy as np
import pytest
from scipy import stats

pytest.importorskip("rliable")
pytest.importorskip("stable_baselines3")

from studies.benchmark import verdict  # noqa: E402


def _rows(family, seeds, values):
    rng_rows = []
    for s_index, seed in enumerate(seeds):
        for t_index, task in enumerate(verdict.TEST_TASKS):
            for episode in range(values.shape[-1]):
                rng_rows.append(
                    {
                        "env": "SphereRoll-v1",
                        "control_dt": 0.1,
                        "condition": "nominal",
                        "task": task,
                        "family": family,
                        "training_seed": seed,
                        "episode": episode,
                        "rms_error": float(values[s_index, t_index, episode]),
                        "failed": bool(values[s_index, t_index, episode] > 1.0),
                    }
                )
    return rng_rows


def test_iqm_and_probability_of_improvement_match_direct_computations():
    rng = np.random.default_rng(1)
    classical = rng.lognormal(np.log(0.02), 0.5, size=(1, 4, 8))
    learned = rng.lognormal(np.log(0.025), 0.5, size=(3, 4, 8))
    rows = _rows("LQR-tuned", [None], classical) + _rows("PPO", [0, 1, 2], learned)
    summary = {s["family"]: s for s in verdict.summarize(rows, reps=300)}
    for family, values in (("LQR-tuned", classical), ("PPO", learned)):
        s = summary[family]
        assert s["iqm"] == pytest.approx(stats.trim_mean(values.ravel(), 0.25), rel=1e-9)
        assert s["iqm_low"] <= s["iqm"] <= s["iqm_high"]
        assert s["runs"] == values.size
        # the intervals are the same on every run
        again = verdict.iqm_interval("key", -values.reshape(-1, 4), 200)
        assert again == verdict.iqm_interval("key", -values.reshape(-1, 4), 200)
    # P(a PPO run has a lower error than an LQR-tuned run), averaged over the tasks
    direct = np.mean(
        [
            np.mean(
                (learned[:, t].ravel()[:, None] < classical[:, t].ravel()[None, :])
                + 0.5 * (learned[:, t].ravel()[:, None] == classical[:, t].ravel()[None, :])
            )
            for t in range(4)
        ]
    )
    ppo = summary["PPO"]
    assert ppo["rival"] == "LQR-tuned"
    assert ppo["p_improvement"] == pytest.approx(direct, abs=1e-12)
    # the vectorized estimate is rliable's own (Mann-Whitney U per task)
    from rliable import metrics

    x = -learned.transpose(0, 2, 1).reshape(-1, 4)
    y = -classical.transpose(0, 2, 1).reshape(-1, 4)
    assert verdict.probability_of_improvement(x, y) == pytest.approx(
        metrics.probability_of_improvement(x, y), abs=1e-12
    )
    assert ppo["p_low"] <= ppo["p_improvement"] <= ppo["p_high"]


def test_figure_eight_velocity_and_acceleration_are_its_derivatives():
    path = verdict.FigureEight(0.8, 20.0)
    t, h = np.linspace(0.0, 20.0, 41), 1e-5
    for ti in t:
        p, v, a = path(ti)
        (p1, v1, _), (p0, v0, _) = path(ti + h), path(ti - h)
        np.testing.assert_allclose(v, (p1 - p0) / (2 * h), atol=1e-8)
        np.testing.assert_allclose(a, (v1 - v0) / (2 * h), atol=1e-7)
    assert np.allclose(path(0.0)[0], 0.0) and np.allclose(path(20.0)[0], 0.0, atol=1e-12)
