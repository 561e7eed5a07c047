"""An animation of the paper circle on the 3D robot: ``python -m studies.animate``.

The unchanged SphereRoll-v1 LQR drives SphereRoll3D-v1 (the heading-frame observation) around
the paper's circle (radius 1 m, period 20 s) from rest. Each frame puts the top view (robot,
reference, trail, scale bar, pendulum angles) beside MuJoCo's 3D view (reference path and
trail on the floor), and the frames go into an animated GIF (``--out``, default
``runs/animation``; the docs' is ``--out docs/animation``). Needs the ``mujoco``, ``render``
and ``plot`` extras and an offscreen OpenGL context (EGL or OSMesa).
"""

from __future__ import annotations

import argparse
from pathlib import Path

import gymnasium as gym
import numpy as np

import sphere_env  # noqa: F401
from baselines import LQR
from sphere_env.cli import HelpFormatter
from sphere_env.rendering import SIZE, TopViewRenderer
from sphere_env.trajectories import PAPER_CIRCLE, path_positions

__all__ = ["frames", "main", "write_gif"]


def frames(control_dt: float = 0.1, episode_time: float = 20.0, every: int = 1):
    """Yield side-by-side RGB frames ``(SIZE, SIZE + width, 3)`` of one episode."""
    env = gym.make(
        "SphereRoll3D-v1",
        task=PAPER_CIRCLE,
        control_dt=control_dt,
        episode_time=episode_time,
        render_mode="rgb_array",
        width=SIZE * 4 // 3,
        height=SIZE,
    )
    top = TopViewRenderer("rgb_array", fps=max(1, round(1 / control_dt)))
    planned = path_positions(PAPER_CIRCLE, env.unwrapped.max_steps * control_dt, 400)
    policy = LQR(control_dt)
    obs, info = env.reset(seed=0)
    history = [(info["position"], info["reference"])]
    step, done = 0, False
    try:
        while True:
            if step % every == 0 or done:
                view = top.draw(
                    history,
                    pendulum_angles=tuple(info["pendulum_tilt"]),
                    time=info["time"],
                    radius=env.unwrapped.params.radius,
                    planned=planned,
                )
                yield np.concatenate([view, env.render()], axis=1)
            if done:
                return
            obs, _, terminated, truncated, info = env.step(policy.predict(obs)[0])
            history.append((info["position"], info["reference"]))
            step, done = step + 1, terminated or truncated
    finally:
        top.close()
        env.close()


def write_gif(path: str | Path, images, frame_ms: int, scale: float = 1.0) -> int:
    """Write ``images`` (scaled by ``scale``) as an endlessly looping GIF; returns the number of
    frames."""
    from PIL import Image

    pictures = []
    for im in images:
        picture = Image.fromarray(np.ascontiguousarray(im))
        if scale != 1.0:
            size = (max(1, round(picture.width * scale)), max(1, round(picture.height * scale)))
            picture = picture.resize(size, Image.LANCZOS)
        pictures.append(picture)
    pictures[0].save(
        path, save_all=True, append_images=pictures[1:], duration=frame_ms, loop=0, optimize=True
    )
    return len(pictures)


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(
        prog="python -m studies.animate",
        description=__doc__.split("\n\n")[0],
        formatter_class=HelpFormatter,
    )
    parser.add_argument("--out", default="runs/animation", help="output directory")
    parser.add_argument("--control-dt", type=float, default=0.1, help="control period, s")
    parser.add_argument("--episode-time", type=float, default=20.0, help="seconds to show")
    parser.add_argument("--every", type=int, default=5, help="keep every N-th control step")
    parser.add_argument("--scale", type=float, default=0.4, help="image scale of the GIF")
    ns = parser.parse_args(argv)
    if ns.every < 1:
        parser.error(f"every must be an integer >= 1, got {ns.every}")
    if not 0.05 <= ns.scale <= 1.0:
        parser.error(f"scale must be in [0.05, 1], got {ns.scale}")
    if not 0.0 < ns.episode_time <= 60.0:
        parser.error(f"episode_time must be in (0, 60] s, got {ns.episode_time}")
    out = Path(ns.out)
    out.mkdir(parents=True, exist_ok=True)
    path = out / "paper_circle_3d.gif"
    try:
        count = write_gif(
            path,
            frames(ns.control_dt, ns.episode_time, ns.every),
            int(round(1000 * ns.control_dt * ns.every)),
            ns.scale,
        )
    except (RuntimeError, ValueError) as exc:
        parser.error(str(exc))
    print(f"{count} frames in {path}")
    return 0


if __name__ == "__main__":
    raise SystemExit(main())
