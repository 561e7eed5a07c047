"""Reference paths in the ground frame: ``traj(t) -> (position, velocity, acceleration)``.

Any callable with that signature works as a reference (each return value a length-2 array in
m, m/s and m/s^2). The three built-in paths are also *parametric*: every one of them is

    p(t) = p0 + v t + r (cos(w t + phase), sin(w t + phase))

so the environments evaluate them inside compiled code, for one robot or thousands.

A path may say where the robot starts through an ``initial_position`` attribute; otherwise
the robot starts at ``traj(0)``'s position.
"""

from __future__ import annotations

import math
from collections.abc import Callable

import numpy as np

from .checks import finite, positive, vec2

__all__ = [
    "Trajectory",
    "Step",
    "Line",
    "Circle",
    "PAPER_CIRCLE",
    "TASKS",
    "sample_task",
    "as_trajectory",
    "evaluate",
    "path_positions",
]

#: Names of the randomized tasks.
TASKS = ("step", "line", "circle")

# Layout of a parametric path vector: (p0x, p0y, vx, vy, r, omega, phase).
N_PATH_PARAMS = 7


class Trajectory:
    """Base of the built-in parametric paths."""

    #: ``(p0x, p0y, vx, vy, r, omega, phase)``
    path_params: np.ndarray
    #: Where the robot starts, m.
    initial_position: np.ndarray

    def __call__(self, t: float):
        p0x, p0y, vx, vy, r, w, ph = self.path_params
        ang = w * t + ph
        c, s = math.cos(ang), math.sin(ang)
        position = np.array([p0x + vx * t + r * c, p0y + vy * t + r * s])
        velocity = np.array([vx - r * w * s, vy + r * w * c])
        acceleration = np.array([-r * w * w * c, -r * w * w * s])
        return position, velocity, acceleration

    def __eq__(self, other) -> bool:
        return (
            type(self) is type(other)
            and np.array_equal(self.path_params, other.path_params)
            and np.array_equal(self.initial_position, other.initial_position)
        )

    def __hash__(self) -> int:
        return hash((type(self).__name__, self.path_params.tobytes()))


class Step(Trajectory):
    """Go to ``target`` and hold it: the paper's step response (Sec. V.A).

    The reference is ``target`` from t = 0 on; the robot starts at rest at ``start``.
    """

    def __init__(self, target, start=(0.0, 0.0)):
        self.target = vec2(target, "target")
        self.initial_position = vec2(start, "start")
        self.path_params = np.array([*self.target, 0.0, 0.0, 0.0, 0.0, 0.0])

    def __repr__(self) -> str:
        return f"Step(target={self.target.tolist()}, start={self.initial_position.tolist()})"


class Line(Trajectory):
    """A straight line at constant ``velocity`` (m/s) from ``start``."""

    def __init__(self, velocity, start=(0.0, 0.0)):
        self.velocity = vec2(velocity, "velocity")
        self.initial_position = vec2(start, "start")
        self.path_params = np.array([*self.initial_position, *self.velocity, 0.0, 0.0, 0.0])

    def __repr__(self) -> str:
        return f"Line(velocity={self.velocity.tolist()}, start={self.initial_position.tolist()})"


class Circle(Trajectory):
    """A circle of ``radius`` (m) run once every ``period`` (s): the paper's curvilinear path.

    Parameters
    ----------
    radius, period : float
        Both in (0, inf).
    center : length-2, default (0, 0)
    phase : float, default 0
        Angle (rad) of the start point as seen from the centre.
    clockwise : bool, default False
    """

    def __init__(self, radius, period, center=(0.0, 0.0), phase=0.0, clockwise=False):
        self.radius = positive(radius, "radius")
        self.period = positive(period, "period")
        self.center = vec2(center, "center")
        self.phase = finite(phase, "phase", "rad")
        self.clockwise = bool(clockwise)
        omega = (-1.0 if self.clockwise else 1.0) * 2.0 * math.pi / self.period
        self.path_params = np.array([*self.center, 0.0, 0.0, self.radius, omega, self.phase])
        self.initial_position = self(0.0)[0]

    def __repr__(self) -> str:
        return (
            f"Circle(radius={self.radius}, period={self.period}, center={self.center.tolist()}, "
            f"phase={self.phase}, clockwise={self.clockwise})"
        )


#: The paper's curvilinear path (Sec. V.B): radius 1 m, one lap in 20 s, centred at the origin,
#: run counterclockwise from (1, 0) m; the robot starts at rest on it.
PAPER_CIRCLE = Circle(1.0, 20.0)


def sample_task(name: str, rng: np.random.Generator) -> Trajectory:
    """Draw a random instance of a named task, starting at the origin.

    - ``"step"``: target at a distance uniform in [0.1, 0.5] m, direction uniform.
    - ``"line"``: speed uniform in [0.05, 0.3] m/s, direction uniform.
    - ``"circle"``: radius uniform in [0.5, 1.5] m, period uniform in [15, 30] s, either
      direction, the start point (the origin) at a uniform angle on the circle.
    """
    if name == "step":
        dist, ang = rng.uniform(0.1, 0.5), rng.uniform(-math.pi, math.pi)
        return Step((dist * math.cos(ang), dist * math.sin(ang)))
    if name == "line":
        speed, ang = rng.uniform(0.05, 0.3), rng.uniform(-math.pi, math.pi)
        return Line((speed * math.cos(ang), speed * math.sin(ang)))
    if name == "circle":
        radius, period = rng.uniform(0.5, 1.5), rng.uniform(15.0, 30.0)
        phase, clockwise = rng.uniform(-math.pi, math.pi), bool(rng.integers(2))
        center = (-radius * math.cos(phase), -radius * math.sin(phase))
        return Circle(radius, period, center=center, phase=phase, clockwise=clockwise)
    raise ValueError(f"task must be one of {TASKS} or a trajectory callable, got {name!r}")


def as_trajectory(task) -> str | Callable:
    """Validate a ``task`` argument: a task name or a callable path."""
    if isinstance(task, str):
        if task not in TASKS:
            raise ValueError(f"task must be one of {TASKS} or a trajectory callable, got {task!r}")
        return task
    if callable(task):
        return task
    raise ValueError(f"task must be one of {TASKS} or a trajectory callable, got {task!r}")


def evaluate(traj, t: float) -> np.ndarray:
    """``(px, py, vx, vy, ax, ay)`` of any path at time ``t``, checked to be finite."""
    try:
        position, velocity, acceleration = traj(t)
    except (TypeError, ValueError) as exc:
        raise ValueError(
            f"trajectory must return (position, velocity, acceleration) at t={t}: {exc}"
        ) from exc
    out = np.concatenate(
        [np.asarray(position, float), np.asarray(velocity, float), np.asarray(acceleration, float)]
    )
    if out.shape != (6,) or not np.all(np.isfinite(out)):
        raise ValueError(
            f"trajectory must return three finite length-2 arrays at t={t}, got {out!r}"
        )
    return out


def path_positions(traj, duration: float, count: int) -> np.ndarray:
    """Positions ``(count, 2)`` of any path at ``count`` instants evenly spread over
    ``[0, duration]`` (to draw the whole path of an episode)."""
    return np.array([evaluate(traj, t)[:2] for t in np.linspace(0.0, duration, count)])
