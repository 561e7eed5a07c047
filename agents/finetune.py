"""Fine-tuning a shipped PPO or LSTM agent (``agents.train --init-from AGENT.pt
--critic-warmup N``): a ``ppo`` agent into PPO, a ``recurrent_ppo`` agent (its LSTM too) into
sb3-contrib's RecurrentPPO."""

from __future__ import annotations

from pathlib import Path

import numpy as np
import torch
from stable_baselines3.common.callbacks import BaseCallback
from stable_baselines3.common.vec_env import VecEnv, VecEnvWrapper, VecNormalize

__all__ = ["CriticWarmup", "init_from_agent"]


def init_from_agent(model, env: VecEnv, path: str) -> None:
    """Copy a shipped agent's actor into ``model`` and its observation statistics into
    ``env``'s VecNormalize, frozen, for fine-tuning (the critic and the action noise start
    afresh): before the first update the model acts exactly as the agent.
    """
    from .shipped import load_policy  # torch weights and metadata

    agent = load_policy(Path(path))
    recurrent = hasattr(model.policy, "lstm_actor")
    wanted = "recurrent_ppo" if recurrent else "ppo"
    if agent.algo != wanted:
        raise ValueError(f"init_from must be a {wanted} agent, got a {agent.algo} agent ({path})")
    head = agent.actor.head if recurrent else agent.actor
    sources = [m for m in head if isinstance(m, torch.nn.Linear)]
    policy = model.policy
    if recurrent:
        if policy.lstm_actor.num_layers != 1 or policy.lstm_actor.hidden_size != agent.lstm_hidden:
            raise ValueError(
                f"init_from's LSTM has one layer of {agent.lstm_hidden}, the model's "
                f"{policy.lstm_actor.num_layers} of {policy.lstm_actor.hidden_size}: use the same "
                "lstm_hidden_size and n_lstm_layers=1"
            )
        policy.lstm_actor.load_state_dict(agent.actor.lstm.state_dict())
    targets = [m for m in policy.mlp_extractor.policy_net if isinstance(m, torch.nn.Linear)]
    targets.append(policy.action_net)
    shapes = [tuple(m.weight.shape) for m in sources]
    if shapes != [tuple(m.weight.shape) for m in targets]:
        raise ValueError(
            f"init_from's actor has layers {shapes}, the model's "
            f"{[tuple(m.weight.shape) for m in targets]}: use the same policy net_arch"
        )
    with torch.no_grad():
        for src, dst in zip(sources, targets, strict=True):
            dst.weight.copy_(src.weight)
            dst.bias.copy_(src.bias)
    norm = agent.metadata.get("obs_norm")
    while not isinstance(env, VecNormalize) and isinstance(env, VecEnvWrapper):
        env = env.venv
    if isinstance(env, VecNormalize) and norm is not None:
        env.obs_rms.mean = np.asarray(norm["mean"], dtype=np.float64)
        env.obs_rms.var = np.asarray(norm["var"], dtype=np.float64)
        # Frozen: running statistics would drift with the new env's observations and change
        # what the copied actor sees (so rewards are not normalized either).
        env.training = False


class CriticWarmup(BaseCallback):
    """Train only the critic for the first ``steps`` env steps (the actor's grads are off),
    so that a copied actor is not moved by the advantages of an untrained critic.
    """

    def __init__(self, steps: int):
        super().__init__()
        self.steps = int(steps)

    def _actor_parameters(self):
        policy = self.model.policy
        if hasattr(policy, "lstm_actor"):  # RecurrentPPO
            yield from policy.lstm_actor.parameters()
        yield from policy.mlp_extractor.policy_net.parameters()
        yield from policy.action_net.parameters()
        yield policy.log_std

    def _set(self, trainable: bool) -> None:
        for param in self._actor_parameters():
            param.requires_grad_(trainable)

    def _on_training_start(self) -> None:
        self._set(False)

    def _on_rollout_end(self) -> None:
        # called before each update: the actor trains once the warm-up steps have run
        self._set(self.num_timesteps > self.steps)

    def _on_step(self) -> bool:
        return True
