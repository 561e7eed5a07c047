"""What a new user runs into: rendering without sound hardware, case of algorithm names."""

from __future__ import annotations

import numpy as np
import pytest

import sphere_env


def test_rgb_array_rendering_does_not_start_the_mixer(monkeypatch):
    pygame = pytest.importorskip("pygame")
    pygame.quit()  # a clean slate: whatever earlier tests started
    # SDL's dummy audio driver always opens, so a pygame.init() would start the mixer here
    monkeypatch.setenv("SDL_AUDIODRIVER", "dummy")
    env = sphere_env.SphereRollEnv(render_mode="rgb_array")
    env.reset(seed=0)
    env.step(np.zeros(2))
    frame = env.render()
    assert frame.ndim == 3 and frame.std() > 0.0
    assert pygame.mixer.get_init() is None  # no audio device opened, so no ALSA noise
    env.close()


def test_load_pretrained_ignores_the_case_of_algo():
    agents = pytest.importorskip("agents")
    lower = agents.load_pretrained("ppo", "SphereRoll-v1", 0.1)
    upper = agents.load_pretrained("PPO", "SphereRoll-v1", 0.1)
    obs = np.linspace(-0.5, 0.5, 14).astype(np.float32)
    np.testing.assert_array_equal(lower.predict(obs)[0], upper.predict(obs)[0])
    with pytest.raises(ValueError, match="shipped agents"):
        agents.load_pretrained("td3", "SphereRoll-v1", 0.1)
