"""Top-view rendering with pygame (imported only when rendering)."""

from __future__ import annotations

import math

import numpy as np

SIZE = 500
MARGIN = 40
GRID = (225, 225, 225)
PLANNED = (240, 200, 170)  # the reference ahead
REFERENCE = (230, 120, 40)
TRAIL = (40, 90, 200)
ROBOT = (20, 50, 140)
#: Scale bar lengths (m) to choose from: the longest one within a quarter of the width.
BAR_LENGTHS = (0.05, 0.1, 0.2, 0.5, 1.0, 2.0, 5.0, 10.0, 20.0, 50.0, 100.0)


class TopViewRenderer:
    """Draws the path travelled, the reference, the sphere and two pendulum-angle dials."""

    def __init__(self, render_mode: str, fps: int):
        try:
            import pygame
        except ImportError as exc:  # pragma: no cover - depends on the install
            raise ImportError("rendering needs pygame: pip install 'sphereroll[render]'") from exc
        self.pygame = pygame
        self.render_mode = render_mode
        self.fps = fps
        # only what drawing needs: pygame.init() would also start the mixer, which prints
        # ALSA errors on a machine without a sound card
        pygame.font.init()
        if render_mode == "human":
            pygame.display.init()
            self.window = pygame.display.set_mode((SIZE, SIZE))
            pygame.display.set_caption("SphereRoll")
        else:
            self.window = None
        self.surface = pygame.Surface((SIZE, SIZE))
        self.clock = pygame.time.Clock()
        self.font = pygame.font.Font(None, 20)
        self.view = (np.zeros(2), 1.0)  # (centre, span in m) of the drawing
        self.scale_bar = (0.0, 0)  # (m, px) of the last frame's scale bar
        self._planned = None

    def _draw_scale_bar(self, scale: float) -> None:
        pg = self.pygame
        fits = [m for m in BAR_LENGTHS if m * scale <= (SIZE - 2 * MARGIN) / 4]
        metres = fits[-1] if fits else BAR_LENGTHS[0]
        px = int(round(metres * scale))
        x1, y = SIZE - MARGIN, SIZE - 20
        pg.draw.line(self.surface, (20, 20, 20), (x1 - px, y), (x1, y), 3)
        for x in (x1 - px, x1):
            pg.draw.line(self.surface, (20, 20, 20), (x, y - 5), (x, y + 5), 2)
        label = self.font.render(f"{metres:g} m", True, (20, 20, 20))
        self.surface.blit(label, (x1 - px / 2 - label.get_width() / 2, y - 20))
        self.scale_bar = (metres, px)

    def _draw_legend(self) -> None:
        pg = self.pygame
        x, y = SIZE - 120, 10
        for k, (label, color) in enumerate(
            (("robot", ROBOT), ("reference", REFERENCE), ("trail", TRAIL), ("ahead", PLANNED))
        ):
            yy = y + 16 * k
            if label == "robot":
                pg.draw.circle(self.surface, color, (x + 10, yy + 7), 6, 2)
            else:
                pg.draw.line(self.surface, color, (x, yy + 7), (x + 20, yy + 7), 3)
            self.surface.blit(self.font.render(label, True, (40, 40, 40)), (x + 28, yy))

    def _fit_view(self, planned, points, radius: float) -> None:
        """Hold the view steady over an episode: fit the planned path when a new one comes,
        and widen (never shrink) only when the robot leaves the view."""
        if planned is not self._planned:
            self._planned = planned
            pts = np.vstack([planned, points])
            lo, hi = pts.min(axis=0) - 2 * radius, pts.max(axis=0) + 2 * radius
            self.view = ((lo + hi) / 2, 1.2 * max(float(np.max(hi - lo)), 0.5))
        center, span = self.view
        far = float(np.max(np.abs(points - center))) + radius
        if far > span / 2:
            self.view = (center, 1.5 * max(span, 2 * far))

    def draw(self, history, pendulum_angles, time: float, radius: float, planned=None):
        """One frame. ``planned``: the reference over the whole episode, (N, 2), which fixes the
        view (same object for the whole episode)."""
        pg = self.pygame
        surf = self.surface
        surf.fill((250, 250, 250))
        positions = np.array([h[0] for h in history]) if history else np.zeros((1, 2))
        references = np.array([h[1] for h in history]) if history else np.zeros((1, 2))
        if planned is None:
            planned = references
        self._fit_view(planned, np.vstack([positions, references]), radius)
        center, span = self.view
        lo, hi = center - span / 2, center + span / 2
        scale = (SIZE - 2 * MARGIN) / span

        def to_px(p):
            return (
                int(SIZE / 2 + (p[0] - center[0]) * scale),
                int(SIZE / 2 - (p[1] - center[1]) * scale),
            )

        # grid every 0.5 m (2 m when zoomed out)
        step = 0.5 if span < 5 else 2.0
        for gx in np.arange(math.floor(lo[0] / step) * step, hi[0] + step, step):
            pg.draw.line(surf, GRID, to_px((gx, lo[1] - span)), to_px((gx, hi[1] + span)))
        for gy in np.arange(math.floor(lo[1] / step) * step, hi[1] + step, step):
            pg.draw.line(surf, GRID, to_px((lo[0] - span, gy)), to_px((hi[0] + span, gy)))
        if len(planned) > 1:
            pg.draw.lines(surf, PLANNED, False, [to_px(p) for p in planned], 1)
        if len(references) > 1:
            pg.draw.lines(surf, REFERENCE, False, [to_px(p) for p in references], 2)
        if len(positions) > 1:
            pg.draw.lines(surf, TRAIL, False, [to_px(p) for p in positions], 2)
        pg.draw.circle(surf, REFERENCE, to_px(references[-1]), 5)
        pg.draw.circle(surf, ROBOT, to_px(positions[-1]), max(3, int(radius * scale)), 2)
        self._draw_scale_bar(scale)
        self._draw_legend()
        # pendulum dials: angle from the downward vertical of each axis
        labels = ("alpha-theta", "beta-phi")
        for i, (angle, label) in enumerate(zip(pendulum_angles, labels, strict=True)):
            cx, cy, r = 40 + i * 80, SIZE - 45, 28
            pg.draw.circle(surf, (200, 200, 200), (cx, cy), r, 1)
            tip = (int(cx + r * math.sin(angle)), int(cy + r * math.cos(angle)))
            pg.draw.line(surf, (60, 60, 60), (cx, cy), tip, 3)
            surf.blit(self.font.render(label, True, (60, 60, 60)), (cx - 30, cy - r - 16))
        surf.blit(self.font.render(f"t = {time:6.2f} s", True, (20, 20, 20)), (10, 10))
        if self.render_mode == "human":
            self.window.blit(surf, (0, 0))
            pg.event.pump()
            pg.display.flip()
            self.clock.tick(self.fps)
            return None
        return np.transpose(np.array(pg.surfarray.pixels3d(surf)), (1, 0, 2)).copy()

    def close(self):
        if self.window is not None:
            self.pygame.display.quit()
        self.pygame.quit()


class RendererOwner:
    """Mixin for an env that draws with ``self._renderer``: ``close`` releases it, and it (with
    the other attributes named in ``_transient``) is left out when the env is pickled."""

    _renderer = None
    _transient: tuple[str, ...] = ("_renderer",)

    def close(self):
        if self._renderer is not None:
            self._renderer.close()
            self._renderer = None

    def __getstate__(self):
        state = self.__dict__.copy()
        for name in self._transient:  # renderers and their scratch data don't pickle
            state.pop(name, None)
        return state
