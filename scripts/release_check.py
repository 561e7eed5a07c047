"""Checks before a release: every shipped agent is small, documented and within its budget.

    python scripts/release_check.py

For each agent in ``agents/pretrained/`` (and ``seeds/``): the weights are at most 2 MiB, the
metadata records the training command, seed, steps and wall time, and the training took at
most 30 minutes (60 on the 3D robot, whose MuJoCo steps are far slower). Prints one line per
agent and exits with 1 if any check fails.
"""

from __future__ import annotations

import json
import sys

from agents.shipped import (
    PRETRAINED_DIR,
    SEEDS_DIR,
    available,
    file_stem,
    training_wall_time_s,
)

MAX_BYTES = 2 * 2**20
BUDGET_MIN = {"SphereRoll3D": 60.0, "SphereRoll": 30.0}


def budget_minutes(env_id: str) -> float:
    return BUDGET_MIN["SphereRoll3D" if env_id.startswith("SphereRoll3D") else "SphereRoll"]


def check(directory) -> list[str]:
    """One problem per line for the agents in ``directory`` (empty when all pass)."""
    problems = []
    for algo, env_id, dt in available(directory):
        stem = file_stem(algo, env_id, dt)
        size = (directory / f"{stem}.pt").stat().st_size
        training = json.loads((directory / f"{stem}.json").read_text()).get("training", {})
        missing = [
            k
            for k in ("command", "seed", "timesteps", "wall_time_s")
            if not training.get(k) and training.get(k) != 0
        ]
        minutes = (training_wall_time_s(training) or 0.0) / 60.0
        status = []
        if size > MAX_BYTES:
            status.append(f"{size} bytes > {MAX_BYTES}")
        if missing:
            status.append(f"training record lacks {missing}")
        if minutes > budget_minutes(env_id):
            status.append(f"trained {minutes:.1f} min > {budget_minutes(env_id):g} min")
        where = directory.relative_to(PRETRAINED_DIR.parent)
        print(f"{where}/{stem}: {'; '.join(status) or 'ok'} ({minutes:.1f} min)")
        problems += [f"{stem}: {s}" for s in status]
    return problems


def main() -> int:
    dirs = [PRETRAINED_DIR, *sorted(p for p in SEEDS_DIR.glob("seed*") if p.is_dir())]
    problems = [p for d in dirs for p in check(d)]
    if problems:
        print(f"error: {len(problems)} release check(s) failed", file=sys.stderr)
        return 1
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
