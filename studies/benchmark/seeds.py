"""Learned agents over training seeds: per-seed results, mean and spread, IQM with bootstrap CIs.

A single training run says little about an algorithm: the same hyperparameters with another seed
can land far off. For every shipped agent with agents of other training seeds beside it
(``agents.shipped.training_seeds``), each seed's agent runs the benchmark's tasks: random
``step``, ``line`` and ``circle`` instances (evaluation seeds ``0 .. episodes-1``, the same for
every agent) and the paper circle. Reported per task:

- each training seed's mean RMS error over the episodes (the shipped agent's seed marked);
- mean and sample standard deviation of those per-seed values;
- the interquartile mean (IQM, the mean of the middle 50 %) over all (training seed, episode)
  runs, with a 95 % percentile-bootstrap confidence interval from resampling those runs, as the
  ``rliable`` library computes it for one task (2000 resamples, fixed generator seed);
- runs whose error ever exceeded 1 m;
- the default and the tuned LQR's IQM on the same episodes (a classical reference).

The paper circle from rest is one deterministic episode per seed, so its IQM is over the
training seeds alone.
"""

from __future__ import annotations

import math
from collections import defaultdict

import numpy as np
from scipy import stats

from agents.shipped import training_seeds

from ..common.episodes import episode_metrics, run_episodes
from ..common.parallel import run_map
from ..common.policies import AGENT_NAME, make_policy
from ..common.reports import fmt_mm, markdown_grid

__all__ = ["REFERENCES", "iqm", "iqm_interval", "markdown", "run", "summarize"]

#: Classical policies run on the same episodes, for reference.
REFERENCES = ("LQR", "LQR-tuned")


def iqm(values) -> float:
    """Interquartile mean: the mean of the middle 50 % (``scipy.stats.trim_mean(x, 0.25)``)."""
    return float(stats.trim_mean(np.asarray(values, dtype=float), 0.25))


def iqm_interval(values, confidence: float = 0.95, resamples: int = 2000) -> tuple[float, float]:
    """Percentile-bootstrap confidence interval of :func:`iqm` (seeded: the same every run)."""
    values = np.asarray(values, dtype=float)
    if len(values) < 2 or np.ptp(values) == 0.0:
        return float(values.mean()), float(values.mean())
    res = stats.bootstrap(
        (values,),
        lambda x, axis: stats.trim_mean(x, 0.25, axis=axis),
        n_resamples=resamples,
        confidence_level=confidence,
        method="percentile",
        rng=np.random.default_rng(0),
    )
    return float(res.confidence_interval.low), float(res.confidence_interval.high)


def _episode_seeds(task: str, episodes: int) -> list[int]:
    return [0] if task == "paper_circle" else list(range(episodes))


def episode_rows(env_id, dt, task, seeds, name, train_seed, policy) -> list[dict]:
    """The rows of one agent (or reference) on one task, an episode per evaluation seed."""
    rows = []
    records = run_episodes(env_id, dt, task, seeds, policy)
    for seed, rec in zip(seeds, records, strict=True):
        metrics = episode_metrics(rec, task)
        rows.append(
            {
                "env": env_id,
                "control_dt": dt,
                "task": task,
                "policy": name,
                "training_seed": train_seed,
                "seed": seed,
                "rms_error": metrics["rms_error"],
                "max_error": metrics["max_error"],
                "failed": metrics["failed"],
            }
        )
    return rows


def run(
    combos, tasks, episodes: int = 10, pretrained_dir=None, jobs=1, scheduler=None
) -> tuple[list[dict], dict[tuple, list[int]]]:
    """Rows (one per agent or reference, task and episode) and the training seeds found.

    ``combos``: ``(algo, env_id, control_dt)`` to study; those with fewer than two training
    seeds are skipped. ``jobs`` and ``scheduler`` as in :func:`studies.common.parallel.run_map`.
    """
    work = []
    found: dict[tuple, list[int]] = {}
    referenced: set[tuple] = set()  # (env, period) whose references already ran
    for algo, env_id, dt in combos:
        agents = training_seeds(algo, env_id, dt, pretrained_dir)
        if len(agents) < 2:
            continue
        found[(algo, env_id, dt)] = [seed for seed, _ in agents]
        players = [(AGENT_NAME[algo], seed, policy) for seed, policy in agents]
        if (env_id, dt) not in referenced:
            players += [(name, None, make_policy(name, env_id, dt)) for name in REFERENCES]
            referenced.add((env_id, dt))
        for task in tasks:
            seeds = _episode_seeds(task, episodes)
            for name, train_seed, policy in players:
                work.append((env_id, dt, task, seeds, name, train_seed, policy))
    results = run_map(episode_rows, work, jobs, scheduler)
    return [row for rows in results for row in rows], found


def summarize(rows: list[dict], found: dict[tuple, list[int]]) -> list[dict]:
    """Per agent, env, period and task: per-seed means, mean, spread, IQM and its CI."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for row in rows:
        groups[(row["policy"], row["env"], row["control_dt"], row["task"])].append(row)
    out = []
    for (algo, env_id, dt), seeds in found.items():
        name = AGENT_NAME[algo]
        for task in dict.fromkeys(r["task"] for r in rows if r["env"] == env_id):
            group = groups.get((name, env_id, dt, task))
            if not group:
                continue
            per_seed = {
                s: float(np.mean([r["rms_error"] for r in group if r["training_seed"] == s]))
                for s in seeds
            }
            values = np.array(list(per_seed.values()))
            runs = [r["rms_error"] for r in group]
            low, high = iqm_interval(runs)
            entry = {
                "policy": name,
                "env": env_id,
                "control_dt": dt,
                "task": task,
                "shipped_seed": seeds[0],
                "training_seeds": seeds,
                "per_seed_rms": [per_seed[s] for s in seeds],
                "mean": float(values.mean()),
                "std": float(values.std(ddof=1)),
                "iqm": iqm(runs),
                "iqm_low": low,
                "iqm_high": high,
                "runs": len(runs),
                "failed": int(sum(r["failed"] for r in group)),
            }
            for ref in REFERENCES:
                ref_rows = groups.get((ref, env_id, dt, task), [])
                entry[f"{ref}_iqm"] = (
                    iqm([r["rms_error"] for r in ref_rows]) if ref_rows else math.nan
                )
            out.append(entry)
    return out


def markdown(summary: list[dict], episodes: int) -> str:
    """The seed table (mm), with a header saying what each column is."""
    lines = [
        "# Learned agents over training seeds",
        "",
        "RMS tracking error (mm) of every training seed's agent (the shipped agent's seed marked",
        f"`*`) on random tasks (evaluation seeds 0-{episodes - 1}, the same for every agent) and",
        "on the paper circle from rest (one episode). `mean +- std`: over the per-seed means;",
        "`IQM [95 % CI]`: interquartile mean over all (training seed, episode) runs with a",
        "percentile-bootstrap interval; `failed`: runs whose error exceeded 1 m. The LQR columns",
        "are the IQM of the default and the tuned LQR on the same episodes.",
        "",
    ]
    header = ["agent", "env", "control_dt (s)", "task", "per seed", "mean +- std"]
    header += ["IQM [95 % CI]", "failed", "LQR", "LQR-tuned"]
    body = []
    for s in summary:
        per_seed = " / ".join(
            f"{seed}{'*' if seed == s['shipped_seed'] else ''}: {fmt_mm(v)}"
            for seed, v in zip(s["training_seeds"], s["per_seed_rms"], strict=True)
        )
        body.append(
            [
                s["policy"],
                s["env"],
                f"{s['control_dt']:g}",
                s["task"],
                per_seed,
                f"{fmt_mm(s['mean'])} +- {fmt_mm(s['std'])}",
                f"{fmt_mm(s['iqm'])} [{fmt_mm(s['iqm_low'])}, {fmt_mm(s['iqm_high'])}]",
                f"{s['failed']}/{s['runs']}",
                fmt_mm(s["LQR_iqm"]),
                fmt_mm(s["LQR-tuned_iqm"]),
            ]
        )
    return "\n".join([*lines, markdown_grid(header, body)]) + "\n"
