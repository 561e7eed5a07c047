"""Callbacks of ``agents.train``: evaluation on fixed episodes and what is saved with the best."""

from __future__ import annotations

import json
from pathlib import Path

from stable_baselines3.common.callbacks import BaseCallback, EvalCallback

__all__ = ["FixedSeedEvalCallback", "SaveBestExtras"]


class FixedSeedEvalCallback(EvalCallback):
    """EvalCallback on the same evaluation episodes every time (eval env reseeded first).

    It also stores VecNormalize statistics and ``best.json`` beside ``best_model.zip``.
    """

    def __init__(self, *args, eval_seed: int, **kwargs):
        super().__init__(*args, **kwargs)
        self.eval_seed = eval_seed

    def _on_step(self) -> bool:
        if self.eval_freq > 0 and self.n_calls % self.eval_freq == 0:
            self.eval_env.seed(self.eval_seed)
        return super()._on_step()


class SaveBestExtras(BaseCallback):
    """Called on a new best model: save VecNormalize statistics and ``best.json``."""

    def __init__(self, out: Path):
        super().__init__()
        self.out = out

    def _on_step(self) -> bool:
        env = self.model.get_vec_normalize_env()
        if env is not None:
            env.save(str(self.out / "best_vecnormalize.pkl"))
        parent = self.parent
        (self.out / "best.json").write_text(
            json.dumps(
                {"mean_reward": float(parent.best_mean_reward), "timesteps": self.num_timesteps}
            )
        )
        return True
