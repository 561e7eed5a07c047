"""Command line of the distillation: DAgger from :class:`baselines.PathFollower3D`.

The follower sees SphereRoll-v1's 14 observation entries and integrates the axle tilt; the
student sees SphereRoll3D-v2's 15, the tilt included: an MLP that keeps no state, or with
``--lstm`` an LSTM actor (``recurrent_ppo_*`` files) that can learn what the follower keeps in
its own (its roll-away mode on steps). It is trained on
random steps (twice as many), lines and circles from env reset seeds 10000 on, never on the
evaluation seeds 0-9 or the paper's circle.

``--init-from AGENT.pt`` refines an agent instead (its sizes, its observation normalization,
its weights as the start of every refit), and ``--near-path R`` with it lets the follower label
only where the robot is within R m of a moving reference, the agent itself everywhere else
(:class:`studies.distill3d.teacher.NearPathTeacher`).
"""

from __future__ import annotations

import argparse
import shlex
import sys
from pathlib import Path

from agents.distill import DaggerConfig, dagger, load_initial_student
from agents.shipped import export_policy, paper_circle_rms
from baselines import PathFollower3D
from sphere_env.checks import positive
from sphere_env.cli import HelpFormatter

from .teacher import NearPathTeacher

ENV_ID = "SphereRoll3D-v2"
#: Training tasks of each round: steps weigh twice (the learned policy's targets are steps).
TASKS = ("step", "step", "line", "circle")
#: SphereRoll-v1's observation entries, which the follower reads.
FOLLOWER_ENTRIES = 14


def follower_view(observation):
    """The follower's observation: v2's without the tilt entry."""
    return observation[:, :FOLLOWER_ENTRIES]


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m studies.distill3d",
        formatter_class=HelpFormatter,
        description=__doc__.split("\n\n")[0],
    )
    parser.add_argument("--out", default="runs/distill3d", help="output directory")
    parser.add_argument("--control-dt", type=float, default=0.1, help="control period, s")
    parser.add_argument("--rounds", type=int, default=6, help="DAgger rounds (the first: expert)")
    parser.add_argument("--episodes", type=int, default=32, help="episodes per task and round")
    parser.add_argument("--hidden", type=int, nargs="+", default=[64, 64], help="layer widths")
    parser.add_argument(
        "--lstm", type=int, default=0, help="LSTM width of a student with memory (0: an MLP)"
    )
    parser.add_argument(
        "--sequence-batch", type=int, default=16, help="episodes per gradient step of an LSTM"
    )
    parser.add_argument("--learning-rate", type=float, default=1e-3, help="Adam's step size")
    parser.add_argument("--epochs", type=int, default=60, help="epochs of each refit")
    parser.add_argument("--seed", type=int, default=0, help="seed of the network's fit")
    parser.add_argument(
        "--init-from", default=None, help="a shipped-format agent (.pt) to refine, not a new one"
    )
    parser.add_argument(
        "--near-path",
        type=float,
        default=None,
        help="with --init-from: the follower labels within this distance (m) of a moving "
        "reference only, the agent itself elsewhere",
    )
    ns = parser.parse_args(argv)
    try:
        config = DaggerConfig(
            env_id=ENV_ID,
            control_dt=ns.control_dt,
            tasks=TASKS,
            rounds=ns.rounds,
            episodes=ns.episodes,
            hidden=ns.hidden,
            lstm_hidden=ns.lstm,
            sequence_batch=ns.sequence_batch,
            learning_rate=ns.learning_rate,
            epochs=ns.epochs,
            seed=ns.seed,
            init_from=ns.init_from,
        )
        if ns.near_path is not None:
            positive(ns.near_path, "near_path")
            if ns.init_from is None:
                raise ValueError("near_path needs init_from: the agent that labels off the path")
        expert = PathFollower3D(ns.control_dt)
        # loaded here so that a bad agent is an error before anything runs
        agent = None if ns.init_from is None else load_initial_student(config)
        if ns.near_path is not None:
            expert = NearPathTeacher(expert, agent, ns.near_path, follower_view)
    except (ValueError, OSError) as exc:
        parser.error(str(exc))
    view = (lambda obs: obs) if ns.near_path is not None else follower_view
    student, history = dagger(config, expert, view)
    wall = history[-1]["wall_time_s"]
    student.metadata["training"] = {
        "command": shlex.join(["python", "-m", "studies.distill3d", *(argv or sys.argv[1:])]),
        "method": "DAgger from baselines.PathFollower3D (studies.distill3d)"
        + ("" if ns.near_path is None else f", near a moving path ({ns.near_path:g} m) only"),
        "seed": ns.seed,
        "timesteps": history[-1]["samples"],
        "wall_time_s": wall,
        "task": list(TASKS),
        "env_kwargs": {},
        "rounds": history,
    }
    student.metadata["evaluation"] = paper_circle_rms(student)
    path = export_policy(student, Path(ns.out))
    print(f"wrote {path} ({wall / 60:.1f} min)")
    return 0
