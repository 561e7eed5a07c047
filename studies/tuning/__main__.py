"""``python -m studies.tuning --out DIR``: tune the classical controllers, write their JSON files.

Each file ``DIR/<family>.json`` holds one entry per env id and control period (the period as
``f"{control_dt:g}"``); an existing file is updated, so periods or families can be tuned in
separate runs. ``baselines/tuned/`` is the shipped ``DIR``.
"""

from __future__ import annotations

import argparse
import json
import shlex
import sys
from pathlib import Path

from .classical import (
    CONTROLLER_MODEL,
    FAIL_ERROR,
    FAIL_PENALTY,
    FAMILIES,
    PLANTS,
    TASKS,
    TRAIN_SEEDS,
    tune_family,
)

DEFAULT_TRIALS = {"ct": 40, "lqr": 40, "mpc": 20}
CONTROLLER_CLASS = {"ct": "ComputedTorquePD", "lqr": "LQR", "mpc": "MPC"}


def build_parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="python -m studies.tuning",
        description="Tune CT gains, LQR weights and MPC weights and horizon on training tasks.",
    )
    add = parser.add_argument
    add("--out", required=True, help="folder of ct.json, lqr.json, mpc.json")
    add("--envs", nargs="+", default=list(CONTROLLER_MODEL), help="env ids")
    add("--control-dts", nargs="+", type=float, default=[0.1, 0.15], help="control periods, s")
    add("--families", nargs="+", default=list(FAMILIES), help=f"drawn from {FAMILIES}")
    for family, n in DEFAULT_TRIALS.items():
        add(f"--trials-{family}", type=int, default=n, help=f"trials per {family} study")
    add("--sampler-seed", type=int, default=0, help="TPE sampler seed")
    add("--quiet", action="store_true", help="no line per trial")
    return parser


def check(args) -> None:
    for env_id in args.envs:
        if env_id not in CONTROLLER_MODEL:
            raise ValueError(f"envs must be drawn from {sorted(CONTROLLER_MODEL)}, got {env_id!r}")
    for family in args.families:
        if family not in FAMILIES:
            raise ValueError(f"families must be drawn from {FAMILIES}, got {family!r}")
        if getattr(args, f"trials_{family}") < 1:
            raise ValueError(f"trials_{family} must be >= 1")
    for dt in args.control_dts:
        if not dt > 0:
            raise ValueError(f"control_dts must be periods in (0, inf) s, got {dt!r}")


def protocol() -> dict:
    return {
        "objective": (
            "minimize the mean over training episodes of the RMS tracking error (m, sampled at "
            f"the control instants, t = 0 included); an episode whose error first reaches "
            f"{FAIL_ERROR} m (or goes non-finite) at entry k of its n scores {FAIL_ERROR} * "
            f"(1 + (n - k) / n) m, at most {FAIL_PENALTY} m; a controller that cannot be built "
            f"scores {FAIL_PENALTY} m"
        ),
        "training_tasks": {
            "tasks": list(TASKS),
            "env_reset_seeds": [TRAIN_SEEDS[0], TRAIN_SEEDS[-1]],
            "plants": {k: v for k, v in PLANTS.items()},
        },
        "test_tasks_never_run": "benchmark evaluation seeds 0-9, the paper circle, robustness",
    }


def main(argv: list[str] | None = None) -> int:
    argv = sys.argv[1:] if argv is None else argv
    parser = build_parser()
    args = parser.parse_args(argv)
    try:
        check(args)
    except ValueError as exc:
        parser.error(str(exc))
    out = Path(args.out)
    out.mkdir(parents=True, exist_ok=True)
    command = "python -m studies.tuning " + " ".join(shlex.quote(a) for a in argv)
    say = None if args.quiet else (lambda line: print(line, file=sys.stderr, flush=True))
    for family in args.families:
        path = out / f"{family}.json"
        table = json.loads(path.read_text()) if path.exists() else {}
        table["controller"] = CONTROLLER_CLASS[family]
        table["protocol"] = protocol()
        entries = table.setdefault("entries", {})
        for env_id in args.envs:
            for dt in args.control_dts:
                trials = getattr(args, f"trials_{family}")
                result = tune_family(family, env_id, dt, trials, args.sampler_seed, progress=say)
                result["command"] = command
                entries.setdefault(env_id, {})[f"{dt:g}"] = result
                path.write_text(json.dumps(table, indent=2) + "\n")
                print(
                    json.dumps(
                        {
                            "family": family,
                            "env": env_id,
                            "control_dt": dt,
                            "score_m": result["score_m"],
                            "default_score_m": result["default_score_m"],
                            "params": result["params"],
                            "budget": result["budget"],
                        }
                    ),
                    flush=True,
                )
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
