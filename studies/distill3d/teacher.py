"""A teacher for refining an agent: the follower near a moving reference, the agent elsewhere.

An agent fine-tuned by RL can start from rest as well as the follower and still trail a moving
reference by a steady few centimetres, which the follower does not. DAgger with this teacher
keeps the agent's own actions wherever it is good (fixed targets, and far from a moving
reference, where it catches up) and teaches the follower's where the robot is already on a
moving reference.
"""

from __future__ import annotations

import numpy as np

from baselines.follower3d import MOVING_SPEED
from sphere_env.checks import positive

__all__ = ["NearPathTeacher"]


class NearPathTeacher:
    """Labels of ``follower`` within ``radius`` of a moving reference, of ``agent`` elsewhere.

    Both run along the trajectory they label, each with its own state (SB3's recurrent
    ``predict``), so that each label is what that policy would do there.

    Parameters
    ----------
    follower
        The expert on the path; sees ``follower_view(observation)``.
    agent
        The agent being refined; sees the whole observation.
    radius : float
        Distance (m) from the reference within which the follower labels, in (0, inf).
    follower_view
        The follower's part of the observation (a batch), e.g. SphereRoll-v1's 14 entries.
    """

    def __init__(self, follower, agent, radius: float, follower_view):
        self.follower, self.agent = follower, agent
        self.radius = positive(radius, "radius")
        self.follower_view = follower_view

    def predict(self, observation, state=None, episode_start=None, deterministic=True):
        """Labels of a batch of heading-frame observations, and both policies' next states."""
        follower_state, agent_state = (None, None) if state is None else state
        follower_action, follower_state = self.follower.predict(
            self.follower_view(observation), follower_state, episode_start
        )
        agent_action, agent_state = self.agent.predict(observation, agent_state, episode_start)
        # reference velocity = velocity error + own velocity (entries 2-3 and 6-7); moving as
        # the follower counts it
        speed = np.hypot(*(observation[:, 2:4] + observation[:, 6:8]).T)
        error = np.hypot(observation[:, 0], observation[:, 1])
        on_path = (speed > MOVING_SPEED) & (error < self.radius)
        action = np.where(on_path[:, None], follower_action, agent_action)
        return action.astype(np.float32), (follower_state, agent_state)
