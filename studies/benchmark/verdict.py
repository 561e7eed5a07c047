"""The verdict: every family on the test tasks, with the statistics RL evaluation asks for.

For each decoupled env and control period where learned agents exist, every family runs the
test set under every condition (the nominal plant and each robustness condition):

- the random ``step``, ``line`` and ``circle`` tasks of the benchmark's evaluation seeds
  ``0 .. episodes-1``;
- a shape no policy was tuned or trained on: :class:`FigureEight` paths (amplitudes of
  0.4-1.2 m, periods of 20 and 30 s), as many as there are evaluation seeds.

A classical family is one controller (deterministic: its runs are the episodes); a learned
family is an algorithm with every training seed found (``agents.shipped.training_seeds``; the
shipped agent alone where no other seed exists): its runs are (training seed, episode) pairs.
The score of a run is its RMS tracking error. Reported with ``rliable``:

- the interquartile mean (IQM) of each family, with a 95 % stratified-bootstrap confidence
  interval (the tasks are the strata);
- the probability that a run of each learned family has a lower error than a run of the
  strongest classical family (the one with the lowest nominal IQM in that cell: picked after
  the fact, which favours the classical side), with its interval;
- performance profiles: the fraction of runs whose RMS error is below each threshold.

Needs the ``stats`` extra (rliable).
"""

from __future__ import annotations

import math
import zlib
from collections import defaultdict

import numpy as np

from agents.shipped import training_seeds
from sphere_env.registration import MODEL_OF_ID

from ..common.episodes import episode_metrics, run_episodes
from ..common.parallel import run_map
from ..common.policies import AGENT_ALGO, AGENT_NAME, make_policy
from ..common.reports import fmt_mm, markdown_grid
from .config import CONDITIONS, Config

__all__ = ["FigureEight", "TEST_TASKS", "markdown", "profiles", "run", "summarize"]

#: The classical families of the verdict: the controllers that track the corrected model too
#: (the paper's PD and fuzzy PD diverge on it; the 3D follower has no decoupled version).
CLASSICAL_FAMILIES = ("CT-tuned", "LQR", "LQR-tuned", "MPC")
#: The learned families: every agent of the decoupled envs.
LEARNED_FAMILIES = tuple(AGENT_NAME.values())
#: Random test tasks, then the held-out shape.
TEST_TASKS = ("step", "line", "circle", "figure_eight")
#: The decoupled envs, where every family has a version.
ENVS = tuple(MODEL_OF_ID)
#: Episode length (s) on the held-out figure-eights: the whole 20 s shape, most of the 30 s one.
FIGURE_EIGHT_TIME = 20.0
#: Thresholds (m) of the performance profiles.
THRESHOLDS = np.geomspace(1e-3, 1.0, 61)


class FigureEight:
    """A figure-eight from rest at the origin, ``p(t) = (a sin wt, (a / 2) sin 2wt)``."""

    def __init__(self, amplitude: float, period: float):
        self.amplitude, self.omega = float(amplitude), 2.0 * math.pi / float(period)
        self.initial_position = np.zeros(2)

    def __call__(self, t: float):
        a, w = self.amplitude, self.omega
        s, c, s2, c2 = math.sin(w * t), math.cos(w * t), math.sin(2 * w * t), math.cos(2 * w * t)
        position = np.array([a * s, 0.5 * a * s2])
        velocity = np.array([a * w * c, a * w * c2])
        acceleration = np.array([-a * w * w * s, -2.0 * a * w * w * s2])
        return position, velocity, acceleration

    def __repr__(self) -> str:
        return f"FigureEight(amplitude={self.amplitude:g}, period={2 * math.pi / self.omega:g})"


def figure_eights(count: int) -> list[FigureEight]:
    """``count`` held-out paths: amplitudes 0.4-1.2 m crossed with periods 20 and 30 s."""
    amplitudes = np.linspace(0.4, 1.2, max(1, math.ceil(count / 2)))
    return [FigureEight(a, p) for a in amplitudes for p in (20.0, 30.0)][:count]


def cells(cfg: Config, pretrained_dir=None) -> list[tuple[str, float]]:
    """The (env, control period) pairs of ``cfg`` where a learned family exists."""
    out = []
    for env_id in (e for e in ENVS if e in cfg.envs):
        for dt in cfg.control_dts:
            if any(
                training_seeds(AGENT_ALGO[a], env_id, dt, pretrained_dir) for a in LEARNED_FAMILIES
            ):
                out.append((env_id, dt))
    return out


def episode_rows(env_id, dt, cond, task, family, train_seed, policy, episodes) -> list[dict]:
    """One family member on one task and condition: a row per test episode."""
    if task == "figure_eight":
        kwargs = {**CONDITIONS[cond], "episode_time": FIGURE_EIGHT_TIME}
        runs = []
        for index, path in enumerate(figure_eights(episodes)):
            (rec,) = run_episodes(env_id, dt, path, [0], policy, kwargs)
            runs.append((index, rec))
    else:
        seeds = list(range(episodes))
        records = run_episodes(env_id, dt, task, seeds, policy, CONDITIONS[cond])
        runs = list(zip(seeds, records, strict=True))
    rows = []
    for episode, rec in runs:
        metrics = episode_metrics(rec, "path")
        rows.append(
            {
                "env": env_id,
                "control_dt": dt,
                "condition": cond,
                "task": task,
                "family": family,
                "training_seed": train_seed,
                "episode": episode,
                "rms_error": metrics["rms_error"],
                "failed": metrics["failed"],
            }
        )
    return rows


def run(cfg: Config, jobs=1, scheduler=None) -> list[dict]:
    """The rows of every family, cell, condition, task and test episode."""
    episodes = cfg.seed_episodes
    conditions = ("nominal", *cfg.conditions)
    work = []
    for env_id, dt in cells(cfg, cfg.pretrained_dir):
        members = [
            (name, None, make_policy(name, env_id, dt))
            for name in CLASSICAL_FAMILIES
            if name in cfg.policies
        ]
        for algo in LEARNED_FAMILIES:
            if algo in cfg.policies:
                found = training_seeds(AGENT_ALGO[algo], env_id, dt, cfg.pretrained_dir)
                members += [(algo, seed, policy) for seed, policy in found]
        for cond in conditions:
            for task in TEST_TASKS:
                for family, seed, policy in members:
                    if policy is not None:
                        work.append((env_id, dt, cond, task, family, seed, policy, episodes))
    results = run_map(episode_rows, work, jobs, scheduler)
    return [row for rows in results for row in rows]


def _score_matrix(rows: list[dict]) -> np.ndarray:
    """Runs x tasks of RMS errors (a run: a training seed and an episode index)."""
    by_task: dict[str, list[float]] = defaultdict(list)
    for r in sorted(rows, key=lambda r: (r["task"], r["training_seed"] or 0, r["episode"])):
        by_task[r["task"]].append(r["rms_error"])
    return np.array([by_task[t] for t in TEST_TASKS if t in by_task]).T


def _rng(key: str) -> int:
    """The bootstrap seed of one estimate, so that the intervals are the same on every run
    and do not depend on how the estimates are spread over workers."""
    return zlib.crc32(key.encode())


def _interval_estimates(score_dict, func, reps: int, seed: int):
    """rliable's stratified bootstrap, seeded. rliable draws its resamples from NumPy's global
    generator (``np.random.choice``) whatever ``random_state`` says, so the global state is set
    to ``seed`` for the call and restored after it."""
    import warnings

    from rliable import library as rly

    saved = np.random.get_state()  # noqa: NPY002  (rliable reads the legacy global state)
    np.random.seed(seed)  # noqa: NPY002
    try:
        with warnings.catch_warnings():
            warnings.filterwarnings(
                "ignore", message="random_state is deprecated", category=FutureWarning
            )
            return rly.get_interval_estimates(score_dict, func, reps=reps)
    finally:
        np.random.set_state(saved)  # noqa: NPY002


def _iqm(scores: np.ndarray) -> np.ndarray:
    from rliable import metrics

    return np.array([metrics.aggregate_iqm(scores)])


def probability_of_improvement(x: np.ndarray, y: np.ndarray) -> float:
    """rliable's ``P(X > Y)`` averaged over the tasks (the Mann-Whitney U over ``n m``, ties
    counting one half), vectorized: ``x`` is (runs, tasks), ``y`` (other runs, tasks)."""
    greater = (x[:, None, :] > y[None, :, :]).mean(axis=(0, 1))
    ties = (x[:, None, :] == y[None, :, :]).mean(axis=(0, 1))
    return float(np.mean(greater + 0.5 * ties))


def iqm_interval(key: str, errors: np.ndarray, reps: int) -> tuple[float, float, float]:
    """``(IQM, low, high)`` of the errors ``(runs, tasks)``, 95 % stratified bootstrap."""
    point, ci = _interval_estimates({key: -errors}, _iqm, reps, _rng(key))  # higher is better
    return float(-point[key][0]), float(-ci[key][1, 0]), float(-ci[key][0, 0])


def improvement_interval(key: str, mine, theirs, reps: int) -> tuple[float, float, float]:
    """``(P, low, high)``: the probability that a run with errors ``mine`` beats one with
    errors ``theirs``, 95 % stratified bootstrap."""
    pairs = {key: (-mine, -theirs)}
    point, ci = _interval_estimates(pairs, probability_of_improvement, reps, _rng(key))
    low, high = np.ravel(ci[key])
    return float(point[key]), float(low), float(high)


def summarize(rows: list[dict], reps: int = 2000, jobs=1, scheduler=None) -> list[dict]:
    """Per cell, condition and family: IQM [95 % CI] (m), runs, failures, and for the learned
    families the probability of improvement over the strongest classical family; the
    estimates run on ``jobs`` processes or a Dask cluster."""
    groups: dict[tuple, list[dict]] = defaultdict(list)
    for r in rows:
        groups[(r["env"], r["control_dt"], r["condition"], r["family"])].append(r)
    scores = {key: _score_matrix(group) for key, group in groups.items()}
    keys = list(groups)
    work = [(repr(key), scores[key], reps) for key in keys]
    estimates = run_map(iqm_interval, work, jobs, scheduler)
    out = []
    for key, (point, low, high) in zip(keys, estimates, strict=True):
        env_id, dt, cond, family = key
        out.append(
            {
                "env": env_id,
                "control_dt": dt,
                "condition": cond,
                "family": family,
                "kind": "learned" if family in LEARNED_FAMILIES else "classical",
                "iqm": point,
                "iqm_low": low,
                "iqm_high": high,
                "runs": int(scores[key].size),
                "training_seeds": sorted({r["training_seed"] for r in groups[key]}, key=str),
                "failed": int(sum(r["failed"] for r in groups[key])),
            }
        )
    nominal: dict[tuple, dict] = defaultdict(dict)
    for s in out:
        if s["condition"] == "nominal" and s["kind"] == "classical":
            nominal[(s["env"], s["control_dt"])][s["family"]] = s["iqm"]
    learned = [
        s for s in out if s["kind"] == "learned" and nominal.get((s["env"], s["control_dt"]))
    ]
    work = []
    for s in learned:
        best = nominal[(s["env"], s["control_dt"])]
        s["rival"] = min(best, key=best.get)
        cell = (s["env"], s["control_dt"], s["condition"])
        key = repr((*cell, s["family"], s["rival"]))
        work.append((key, scores[(*cell, s["family"])], scores[(*cell, s["rival"])], reps))
    for s, (p, low, high) in zip(
        learned, run_map(improvement_interval, work, jobs, scheduler), strict=True
    ):
        s["p_improvement"], s["p_low"], s["p_high"] = p, low, high
    return out


def profiles(rows: list[dict]) -> dict[tuple, np.ndarray]:
    """Per (env, period, condition, family): the fraction of runs below each threshold."""
    groups: dict[tuple, list[float]] = defaultdict(list)
    for r in rows:
        groups[(r["env"], r["control_dt"], r["condition"], r["family"])].append(r["rms_error"])
    return {
        key: (np.asarray(v)[:, None] < THRESHOLDS[None, :]).mean(axis=0)
        for key, v in groups.items()
    }


def markdown(summary: list[dict], episodes: int, conditions) -> str:
    """The headline table: family x condition, IQM [95 % CI] in mm, per cell; and the
    probability of improvement of each learned family over the strongest classical one."""
    lines = [
        "# The verdict: families on the test tasks",
        "",
        f"IQM of the RMS tracking error (mm) over the test tasks (random steps, lines, circles "
        f"of evaluation seeds 0-{episodes - 1} and {episodes} held-out figure-eights) with its "
        "95 % stratified-bootstrap interval (rliable); a learned family's runs are (training "
        "seed, episode) pairs. `P(better)`: the probability that a learned run has a lower "
        "error than a run of the strongest classical family in that cell (the lowest nominal "
        "IQM), with its interval. `*`: some runs failed (error above 1 m).",
    ]
    by_cell: dict[tuple, list[dict]] = defaultdict(list)
    for s in summary:
        by_cell[(s["env"], s["control_dt"])].append(s)
    for (env_id, dt), group in by_cell.items():
        cell = {(s["family"], s["condition"]): s for s in group}
        families = list(dict.fromkeys(s["family"] for s in group))
        body = []
        for family in families:
            cells_ = []
            for cond in conditions:
                s = cell.get((family, cond))
                if s is None:
                    cells_.append("-")
                    continue
                mark = "*" if s["failed"] else ""
                text = f"{fmt_mm(s['iqm'])} [{fmt_mm(s['iqm_low'])}, {fmt_mm(s['iqm_high'])}]"
                cells_.append(text + mark)
            seeds = cell.get((family, "nominal"), {}).get("training_seeds", [None])
            count = len(seeds)
            label = family if seeds == [None] else f"{family} ({count} seed{'s' * (count > 1)})"
            body.append([label, *cells_])
        lines += ["", f"## {env_id}, control period {dt:g} s", ""]
        lines.append(markdown_grid(["family", *conditions], body))
        better = []
        for family in LEARNED_FAMILIES:
            row = [cell.get((family, c)) for c in conditions]
            if not any(s and "p_improvement" in s for s in row):
                continue
            rival = next(s["rival"] for s in row if s and "rival" in s)
            better.append(
                [f"{family} over {rival}"]
                + [
                    f"{s['p_improvement']:.2f} [{s['p_low']:.2f}, {s['p_high']:.2f}]"
                    if s and "p_improvement" in s
                    else "-"
                    for s in row
                ]
            )
        if better:
            lines += ["", markdown_grid(["P(better)", *conditions], better)]
    return "\n".join(lines) + "\n"


def sentences(summary: list[dict], conditions) -> str:
    """The verdict in plain sentences, per cell: the strongest classical family against the
    best learned one (lowest nominal IQM), and the probability of improvement per condition."""
    by_cell: dict[tuple, dict] = defaultdict(dict)
    for s in summary:
        by_cell[(s["env"], s["control_dt"])][(s["family"], s["condition"])] = s
    lines, wins, total = [], [], 0
    for (env_id, dt), cell in by_cell.items():
        nominal = {f: s for (f, c), s in cell.items() if c == "nominal"}
        learned = [s for s in nominal.values() if s["kind"] == "learned" and "rival" in s]
        if not learned:
            continue
        best = min(learned, key=lambda s: s["iqm"])
        rival = nominal[best["rival"]]
        probs = {c: cell[(best["family"], c)] for c in conditions if (best["family"], c) in cell}
        total += len(probs)
        won = [
            c
            for c, s in probs.items()
            if s["iqm"] <= cell[(s["rival"], c)]["iqm"] and s["p_improvement"] > 0.5
        ]
        wins += [f"{env_id} {dt:g} s {c}" for c in won]
        others = [s["p_improvement"] for c, s in probs.items() if c != "nominal"]
        lines.append(
            f"- **{env_id}, {dt:g} s**: the strongest classical family, {rival['family']}, has "
            f"an IQM of {fmt_mm(rival['iqm'])} mm [{fmt_mm(rival['iqm_low'])}, "
            f"{fmt_mm(rival['iqm_high'])}]; the best learned one, {best['family']}, "
            f"{fmt_mm(best['iqm'])} mm [{fmt_mm(best['iqm_low'])}, {fmt_mm(best['iqm_high'])}]. "
            f"In a random pair of runs, {best['family']} has the lower error with probability "
            f"{best['p_improvement']:.2f} [{best['p_low']:.2f}, {best['p_high']:.2f}] on the "
            f"nominal plant"
            + (
                f", {min(others):.2f}-{max(others):.2f} under the robustness conditions"
                if others
                else ""
            )
            + "."
        )
    verdict = (
        f"The best learned family is at or below the strongest classical one with a probability "
        f"of improvement above 0.5 in {len(wins)} of {total} (cell, condition) pairs"
        + (f": {', '.join(wins)}." if wins else ".")
    )
    return "\n".join(lines + ["", verdict])
