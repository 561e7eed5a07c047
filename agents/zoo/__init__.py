"""rl-zoo3 hyperparameters as Python modules, usable from an installed package.

``python -m rl_zoo3.train --algo sac --env SphereRoll-v1 --gym-packages sphere_env
--conf-file agents.zoo.sac`` reads :data:`agents.zoo.sac.hyperparams`, the content of
``agents/zoo/sac.yml`` (the same file works as ``--conf-file PATH``).
"""

from pathlib import Path

import yaml

ZOO_DIR = Path(__file__).resolve().parent


def load(algo: str) -> dict:
    """The rl-zoo3 hyperparameter table of ``algo`` (``"ppo"`` or ``"sac"``)."""
    path = ZOO_DIR / f"{algo}.yml"
    if not path.exists():
        choices = sorted(p.stem for p in ZOO_DIR.glob("*.yml"))
        raise ValueError(f"algo must be one of {choices}, got {algo!r}")
    with open(path) as fh:
        return yaml.safe_load(fh)
