"""Entry points of the registered ids: each id fixes its model.

``gym.make("SphereRoll-v1", model="paper")`` would otherwise build the printed model under the
corrected model's id; these entry points refuse a ``model`` that contradicts the id (the same
one is accepted). ``SphereRollEnv(model=...)`` stays the way to choose the model freely.
"""

from __future__ import annotations

from .sphere_roll import SphereRollEnv

__all__ = ["MODEL_OF_ID", "decoupled_model", "make_v0", "make_v1", "make_vec_v0", "make_vec_v1"]

#: The model each registered id stands for.
MODEL_OF_ID = {"SphereRoll-v0": "paper", "SphereRoll-v1": "rolling"}


def decoupled_model(env_id: str) -> str:
    """The decoupled model (``"paper"`` or ``"rolling"``) of ``env_id``: a model-based
    controller's own model on that env. The 3D robot rolls as the corrected model says, so
    ``SphereRoll3D-v0`` and ``-v1`` (and any other id) map to ``"rolling"``."""
    return MODEL_OF_ID.get(env_id, "rolling")


def _model(env_id: str, kwargs: dict) -> str:
    model = MODEL_OF_ID[env_id]
    given = kwargs.pop("model", model)
    if given != model:
        others = [i for i, m in MODEL_OF_ID.items() if m == given]
        hint = f"; use {others[0]} for model={given!r}" if others else ""
        raise ValueError(
            f"model is set by the id: {env_id} has model={model!r}, got {given!r}{hint}"
        )
    return model


def _env_maker(env_id: str):
    def make(**kwargs) -> SphereRollEnv:
        return SphereRollEnv(model=_model(env_id, kwargs), **kwargs)

    return make


def _vector_maker(env_id: str):
    def make(num_envs: int = 1, **kwargs):
        from .vector import SphereRollVectorEnv

        return SphereRollVectorEnv(num_envs, model=_model(env_id, kwargs), **kwargs)

    return make


make_v0 = _env_maker("SphereRoll-v0")
make_v1 = _env_maker("SphereRoll-v1")
make_vec_v0 = _vector_maker("SphereRoll-v0")
make_vec_v1 = _vector_maker("SphereRoll-v1")
