"""``rgb_array`` frames of the 3D robot: MuJoCo's scene with the reference path and the trail."""

from __future__ import annotations

import gymnasium as gym
import mujoco
import numpy as np

from ..trajectories import path_positions
from ._headless import offscreen_renderer

__all__ = ["PATH_RGBA", "TRAIL_RGBA", "SceneRenderer"]

#: Colours of the reference path and of the robot's trail in rgb_array frames.
PATH_RGBA = np.array([1.0, 0.55, 0.1, 1.0], dtype=np.float32)
TRAIL_RGBA = np.array([0.15, 0.35, 0.9, 1.0], dtype=np.float32)


def _draw_polyline(scene, points: np.ndarray, rgba: np.ndarray, width: float) -> None:
    """Add a flat polyline on the floor to a ``mujoco.MjvScene`` (as long as it has room)."""
    for p0, p1 in zip(points[:-1], points[1:], strict=True):
        if scene.ngeom >= scene.maxgeom:
            return
        if np.allclose(p0, p1):
            continue
        geom = scene.geoms[scene.ngeom]
        mujoco.mjv_initGeom(
            geom, mujoco.mjtGeom.mjGEOM_CAPSULE, np.zeros(3), np.zeros(3), np.zeros(9), rgba
        )
        start = np.array([p0[0], p0[1], 0.002])
        end = np.array([p1[0], p1[1], 0.002])
        mujoco.mjv_connector(geom, mujoco.mjtGeom.mjGEOM_CAPSULE, width, start, end)
        scene.ngeom += 1


class SceneRenderer:
    """``render()`` of :class:`~sphere_env.robot3d.SphereRoll3DEnv`: the tracking camera's
    view, with the episode's reference path (orange) and the robot's trail (blue) drawn on the
    floor. It renders a copy of the state, so drawing never touches the simulation."""

    def render(self):
        if self.render_mode is None:
            gym.logger.warn("render() called without render_mode; pass render_mode='rgb_array'.")
            return None
        if self._renderer is None:
            self._renderer = offscreen_renderer(self.mj_model, self.height, self.width)
        self.mj_data.mocap_pos[self._target_mocap] = (self._ref[0], self._ref[1], 0.0)
        mujoco.mj_forward(self.mj_model, self._render_data())
        self._renderer.update_scene(self._render_data_cache, camera="track")
        if self._planned is None:  # the whole episode's reference, drawn on the floor
            self._planned = path_positions(self.trajectory, self.max_steps * self.control_dt, 200)
        scene = self._renderer.scene  # the reference (orange) and the trail (blue) on the floor
        _draw_polyline(scene, self._planned, PATH_RGBA, 0.04 * self.params.radius)
        trail = np.array(self._trail)
        stride = max(1, len(trail) // 300)
        _draw_polyline(scene, trail[::stride], TRAIL_RGBA, 0.06 * self.params.radius)
        return self._renderer.render().copy()

    def _render_data(self):
        # Render from a copy so drawing never touches the simulation's warm start.
        cache = getattr(self, "_render_data_cache", None)
        if cache is None:
            cache = self._render_data_cache = mujoco.MjData(self.mj_model)
        cache.qpos[:] = self.mj_data.qpos
        cache.qvel[:] = self.mj_data.qvel
        cache.mocap_pos[:] = self.mj_data.mocap_pos
        return cache
