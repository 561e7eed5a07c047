"""Test-wide settings: headless rendering."""

import os

os.environ.setdefault("SDL_VIDEODRIVER", "dummy")  # pygame without a display
os.environ.setdefault("MUJOCO_GL", "egl")  # MuJoCo's offscreen renderer, where available
