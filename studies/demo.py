"""A short demo rollout: ``python -m studies.demo``.

Drives SphereRoll-v0 (the paper's model) around the paper's circle (radius 1 m, period 20 s)
with a crude proportional-derivative rule on the observation and prints the tracking error.
The rule does not work on SphereRoll-v1, whose pendulum dynamics are unstable: see the LQR in
``baselines``.
"""

from __future__ import annotations

import argparse

import gymnasium as gym
import numpy as np

import sphere_env  # noqa: F401
from sphere_env import Obs
from sphere_env.cli import HelpFormatter
from sphere_env.trajectories import PAPER_CIRCLE


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        formatter_class=HelpFormatter,
        prog="python -m studies.demo",
        description="Roll SphereRoll once and print the error.",
    )
    parser.add_argument("--env", default="SphereRoll-v0", choices=["SphereRoll-v0"])
    parser.add_argument("--control-dt", type=float, default=0.01)
    args = parser.parse_args(argv)
    env = gym.make(args.env, task=PAPER_CIRCLE, control_dt=args.control_dt)
    obs, info = env.reset(seed=0)
    errors = []
    done = False
    while not done:
        # push along the error: tau_y moves x (x = R phi), tau_x moves y (y = -R theta)
        push = obs[Obs.POS_ERROR] * 2.0 + obs[Obs.VEL_ERROR] * 1.0
        action = np.array([-push[1], push[0]])
        obs, reward, terminated, truncated, info = env.step(np.clip(action, -1, 1))
        errors.append(info["tracking_error"])
        done = terminated or truncated
    errors = np.array(errors)
    print(f"{args.env}: {len(errors)} steps of {args.control_dt} s on a 1 m circle")
    print(f"tracking error: RMS {np.sqrt(np.mean(errors**2)):.3f} m, max {errors.max():.3f} m")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
