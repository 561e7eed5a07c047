"""Shipped agents: deterministic actors stored as torch weights plus plain JSON metadata.

An SB3 ``.zip`` file unpickles arbitrary objects (cloudpickle) when loaded, so a model zip
runs code from whoever wrote it. Shipped agents therefore keep only what the deterministic
policy needs: the actor network's weights in ``<name>.pt`` (a plain ``state_dict`` of
tensors, read with ``torch.load(..., weights_only=True)``) and, in ``<name>.json``, its
architecture, the observation normalization statistics, and how it was trained (command, seed,
steps, wall time).

The actor maps a normalized observation through an MLP; PPO's action is its output clipped to
[-1, 1] (as SB3's ``predict`` clips), SAC's is its ``tanh``. ``predict`` matches SB3's
``model.predict(..., deterministic=True)`` on the VecNormalize-d observation.
"""

from __future__ import annotations

import json
import math
import re
from pathlib import Path

import numpy as np
import torch
from torch import nn

from . import algos
from .actors import PretrainedPolicy, build_actor
from .hyperparameters import action_metadata
from .recurrent import RecurrentActor, RecurrentPolicy

__all__ = [
    "PRETRAINED_DIR",
    "SEEDS_DIR",
    "PretrainedPolicy",
    "available",
    "export_policy",
    "export_run",
    "find_pretrained",
    "load_policy",
    "load_pretrained",
    "paper_circle_rms",
    "policy_from_sb3",
    "training_seeds",
    "training_wall_time_s",
    "write_index",
]

PRETRAINED_DIR = Path(__file__).with_name("pretrained")
#: Agents of other training seeds, same hyperparameters: ``SEEDS_DIR/seed<N>/<stem>.pt``.
SEEDS_DIR = PRETRAINED_DIR / "seeds"
FORMAT_VERSION = 1


# -- conversion from SB3 -------------------------------------------------------------------
def policy_from_sb3(model, vec_normalize=None, **metadata) -> PretrainedPolicy:
    """The deterministic actor of an SB3 PPO or SAC (or sb3-contrib TQC, or SBX SAC or TQC)
    ``model`` as a :class:`PretrainedPolicy`, of an sb3-contrib RecurrentPPO as a
    :class:`agents.recurrent.RecurrentPolicy`.

    ``vec_normalize`` is the ``VecNormalize`` whose observation statistics the model was trained
    with (or None). Extra ``metadata`` (``env_id``, ``control_dt``, ...) is stored as given.
    """
    from stable_baselines3 import PPO, SAC

    if type(model).__module__.startswith("sbx."):
        return _policy_from_sbx(model, vec_normalize, **metadata)
    lstm = getattr(model.policy, "lstm_actor", None)  # sb3-contrib's RecurrentPPO
    # SAC and sb3-contrib's TQC share one squashed actor (TQC by name: sb3-contrib is optional)
    squashed = "sac" if isinstance(model, SAC) else "tqc" if type(model).__name__ == "TQC" else None
    if lstm is not None:
        if lstm.num_layers != 1:
            raise ValueError(
                f"model's LSTM must have one layer to be exported, got {lstm.num_layers}"
            )
        algo = "recurrent_ppo"
        body = model.policy.mlp_extractor.policy_net
        head = model.policy.action_net
        activation = algos.activation_name(model.policy.activation_fn)
    elif isinstance(model, PPO):
        algo = "ppo"
        body = model.policy.mlp_extractor.policy_net
        head = model.policy.action_net
        activation = algos.activation_name(model.policy.activation_fn)
    elif squashed is not None:
        algo = squashed
        body = model.actor.latent_pi
        head = model.actor.mu
        activation = algos.activation_name(model.actor.activation_fn)
        if model.actor.use_sde:
            raise ValueError("model must be trained with use_sde=False to be exported")
    else:
        raise ValueError(
            f"model must be a stable-baselines3 PPO or SAC or an sb3-contrib RecurrentPPO or TQC, "
            f"got {type(model)!r}"
        )
    linears = [m for m in body if isinstance(m, nn.Linear)] + [head]
    hidden = [m.out_features for m in linears[:-1]]
    if lstm is not None:
        obs_dim = lstm.input_size
        actor = RecurrentActor(obs_dim, lstm.hidden_size, hidden, head.out_features, activation)
        actor.lstm.load_state_dict(lstm.state_dict())
        targets = [m for m in actor.head if isinstance(m, nn.Linear)]
    else:
        obs_dim = linears[0].in_features
        actor = build_actor(obs_dim, hidden, head.out_features, activation)
        targets = [m for m in actor if isinstance(m, nn.Linear)]
    with torch.no_grad():
        for src, dst in zip(linears, targets, strict=True):
            dst.weight.copy_(src.weight)
            dst.bias.copy_(src.bias)
    meta = _metadata(algo, obs_dim, head.out_features, hidden, activation, vec_normalize, metadata)
    if lstm is not None:
        meta["lstm_hidden"] = lstm.hidden_size
        return RecurrentPolicy(actor, meta)
    return PretrainedPolicy(actor, meta)


def _policy_from_sbx(model, vec_normalize, **metadata) -> PretrainedPolicy:
    """The deterministic actor of an SBX SAC or TQC: its flax MLP (``Dense_0 ... Dense_n`` the
    hidden layers, then the mean and the log-std heads) copied into a torch one, the mean's
    ``tanh`` as its action, as SBX's deterministic ``predict``."""
    names = {v.lower(): k for k, v in algos.SBX.items()}
    algo = names.get(type(model).__name__.lower())
    actor_module = model.policy.actor
    if algo is None or type(actor_module).__name__ != "SquashedGaussianActor":
        raise ValueError(f"model must be an SBX SAC or TQC, got {type(model)!r}")
    if model.policy.use_sde:
        raise ValueError("model must be trained with use_sde=False to be exported")
    # by name: a loaded model holds unpickled copies of flax's functions
    activation = getattr(actor_module.activation_fn, "__name__", None)
    if activation not in algos.ACTIVATIONS:
        raise ValueError(
            f"activation_fn must be one of {tuple(algos.ACTIVATIONS)}, "
            f"got {actor_module.activation_fn!r}"
        )
    params = model.policy.actor_state.params["params"]
    hidden = list(actor_module.net_arch)
    dense = [params[f"Dense_{i}"] for i in range(len(hidden) + 1)]  # the hidden layers, the mean
    obs_dim, act_dim = dense[0]["kernel"].shape[0], dense[-1]["kernel"].shape[1]
    actor = build_actor(obs_dim, hidden, act_dim, activation)
    targets = [m for m in actor if isinstance(m, nn.Linear)]
    with torch.no_grad():
        for src, dst in zip(dense, targets, strict=True):
            dst.weight.copy_(torch.tensor(np.array(src["kernel"]).T))
            dst.bias.copy_(torch.tensor(np.array(src["bias"])))
    meta = _metadata(algo, obs_dim, act_dim, hidden, activation, vec_normalize, metadata)
    return PretrainedPolicy(actor, meta)


def _metadata(algo, obs_dim, act_dim, hidden, activation, vec_normalize, metadata) -> dict:
    """The JSON metadata of an exported actor; ``metadata`` (``env_id``, ``control_dt``, ...)
    as given."""
    obs_norm = None
    if vec_normalize is not None and vec_normalize.norm_obs:
        obs_norm = {
            "mean": vec_normalize.obs_rms.mean.tolist(),
            "var": vec_normalize.obs_rms.var.tolist(),
            "epsilon": float(vec_normalize.epsilon),
            "clip_obs": float(vec_normalize.clip_obs),
        }
    metadata = dict(metadata)
    return {
        "format": FORMAT_VERSION,
        "algo": algo,
        "env_id": metadata.pop("env_id", None),
        "control_dt": metadata.pop("control_dt", None),
        "obs_dim": obs_dim,
        "act_dim": act_dim,
        "hidden": hidden,
        "activation": activation,
        "squash": algos.SQUASH[algo],
        "obs_norm": obs_norm,
        **metadata,
    }


def file_stem(algo: str, env_id: str, control_dt: float) -> str:
    return f"{algo}_{env_id}_dt{control_dt:g}"


def export_policy(policy: PretrainedPolicy, directory: str | Path) -> Path:
    """Write ``<algo>_<env_id>_dt<control_dt>.pt`` and ``.json`` into ``directory``."""
    directory = Path(directory)
    directory.mkdir(parents=True, exist_ok=True)
    stem = file_stem(policy.algo, policy.env_id, policy.control_dt)
    torch.save(policy.actor.state_dict(), directory / f"{stem}.pt")
    (directory / f"{stem}.json").write_text(json.dumps(policy.metadata, indent=2) + "\n")
    return directory / f"{stem}.pt"


def load_policy(path: str | Path) -> PretrainedPolicy:
    """Load ``<stem>.pt`` with ``<stem>.json`` beside it (weights only, no unpickling).

    An actor with ``lstm_hidden`` in its metadata loads as
    :class:`agents.recurrent.RecurrentPolicy`."""
    path = Path(path)
    meta = json.loads(path.with_suffix(".json").read_text())
    if meta.get("format") != FORMAT_VERSION:
        raise ValueError(f"format must be {FORMAT_VERSION}, got {meta.get('format')!r} in {path}")
    if "lstm_hidden" in meta:  # an actor with memory (agents.recurrent)
        actor = RecurrentActor.from_metadata(meta)
        cls = RecurrentPolicy
    else:
        actor = build_actor(meta["obs_dim"], meta["hidden"], meta["act_dim"], meta["activation"])
        cls = PretrainedPolicy
    actor.load_state_dict(torch.load(path.with_suffix(".pt"), weights_only=True))
    return cls(actor, meta)


def available(directory: str | Path | None = None) -> list[tuple[str, str, float]]:
    """``(algo, env_id, control_dt)`` of every agent in ``directory`` (default: shipped)."""
    directory = Path(directory) if directory is not None else PRETRAINED_DIR
    found = []
    for meta_path in sorted(directory.glob("*.json")):
        meta = json.loads(meta_path.read_text())
        if meta.get("format") == FORMAT_VERSION and meta_path.with_suffix(".pt").exists():
            found.append((meta["algo"], meta["env_id"], float(meta["control_dt"])))
    return found


def load_pretrained(
    algo: str,
    env_id: str = "SphereRoll-v1",
    control_dt: float = 0.1,
    directory: str | Path | None = None,
) -> PretrainedPolicy:
    """A shipped agent: ``load_pretrained("ppo", "SphereRoll-v1", 0.1).predict(obs)``.

    ``algo`` is case-insensitive. Raises ``ValueError`` listing the available
    ``(algo, env_id, control_dt)`` when there is no agent for this combination.
    """
    directory = Path(directory) if directory is not None else PRETRAINED_DIR
    choices = available(directory)
    key = algo.lower() if isinstance(algo, str) else algo  # "PPO" as well as "ppo"
    for a, e, dt in choices:
        if a == key and e == env_id and math.isclose(dt, float(control_dt), rel_tol=1e-9):
            return load_policy(directory / f"{file_stem(a, e, dt)}.pt")
    listing = ", ".join(f"({a!r}, {e!r}, {dt:g})" for a, e, dt in choices) or "none"
    raise ValueError(
        f"(algo, env_id, control_dt) must be one of the shipped agents: {listing}; "
        f"got ({algo!r}, {env_id!r}, {control_dt!r})"
    )


def find_pretrained(
    algo: str, env_id: str, control_dt: float | None = None, directory: str | Path | None = None
) -> PretrainedPolicy | None:
    """The shipped agent of ``(algo, env_id, control_dt)``, or None where there is none;
    ``control_dt=None`` takes the first of any control period."""
    for a, e, dt in available(directory):
        if (a, e) == (algo, env_id) and (
            control_dt is None or math.isclose(dt, float(control_dt), rel_tol=1e-9)
        ):
            return load_pretrained(a, e, dt, directory=directory)
    return None


def training_seeds(
    algo: str, env_id: str, control_dt: float, directory: str | Path | None = None
) -> list[tuple[int, PretrainedPolicy]]:
    """``(training seed, policy)`` of every agent of this combination, the shipped one first.

    The shipped agent comes from ``directory`` (default: shipped), the others from its
    ``seeds/seed<N>/`` folders. Empty when there is no shipped agent.
    """
    directory = Path(directory) if directory is not None else PRETRAINED_DIR
    try:
        shipped = load_pretrained(algo, env_id, control_dt, directory=directory)
    except ValueError:
        return []
    out = [(_training_seed(shipped), shipped)]
    for folder in sorted((directory / "seeds").glob("seed*")):
        try:
            policy = load_pretrained(algo, env_id, control_dt, directory=folder)
        except ValueError:
            continue
        out.append((_training_seed(policy), policy))
    return out


def _training_seed(policy: PretrainedPolicy) -> int | None:
    return (policy.metadata.get("training") or {}).get("seed")


def export_run(
    run_dir: str | Path, directory: str | Path, which: str = "best", evaluation: dict | None = None
) -> Path:
    """Export ``RUN/<which>_model.zip`` (+ VecNormalize statistics) of an ``agents.train`` run.

    The metadata records the run's command, seed, steps and wall time from ``RUN/run.json``,
    and ``evaluation`` (default: :func:`paper_circle_rms` of the exported policy).
    This loads the run's own ``.zip`` (cloudpickle): use it on runs you made yourself.
    """
    import pickle

    run_dir = Path(run_dir)
    record = json.loads((run_dir / "run.json").read_text())
    algo = record["args"]["algo"]
    model = algos.algorithm(algo).load(str(run_dir / f"{which}_model.zip"), device="cpu")
    vecnorm = None
    stats = run_dir / f"{which}_vecnormalize.pkl"
    if stats.exists():
        with open(stats, "rb") as fh:  # VecNormalize pickles without its env
            vecnorm = pickle.load(fh)
    best = run_dir / "best.json"
    training = {
        "command": record["command"],
        "seed": record["seed"],
        "timesteps": record["timesteps"],
        "wall_time_s": record["wall_time_s"],
        "task": record["args"]["task"],
        "env_kwargs": record["args"].get("env_kwargs", []),
        "hyperparams": record["hyperparams"],
        "gamma": record["gamma"],
        "n_envs": record["n_envs"],
        "exported_model": which,
        "best_eval": json.loads(best.read_text()) if best.exists() else None,
    }
    extra = action_metadata(record["hyperparams"])
    policy = policy_from_sb3(
        model,
        vecnorm,
        env_id=record["args"]["env"],
        control_dt=record["args"]["control_dt"],
        training=training,
        **extra,
    )
    policy.metadata["evaluation"] = paper_circle_rms(policy) if evaluation is None else evaluation
    return export_policy(policy, directory)


def paper_circle_rms(policy: PretrainedPolicy, env_id: str | None = None) -> dict[str, float]:
    """RMS and maximum error (m) of ``policy`` on the paper's circle from rest.

    Radius 1 m, period 20 s, one lap, at the policy's ``control_dt``, on ``env_id`` (default
    the policy's own env); errors sampled at the control instants, t = 0 included.
    """
    import gymnasium as gym

    import sphere_env  # noqa: F401
    from sphere_env.trajectories import PAPER_CIRCLE

    env = gym.make(env_id or policy.env_id, task=PAPER_CIRCLE, control_dt=policy.control_dt)
    obs, info = env.reset(seed=0)
    errors = [info["tracking_error"]]
    done, state, start = False, None, True
    while not done:
        action, state = policy.predict(obs, state, np.array([start]))
        start = False
        obs, _, terminated, truncated, info = env.step(action)
        errors.append(info["tracking_error"])
        done = terminated or truncated
    err = np.asarray(errors)
    return {
        "paper_circle_rms_m": float(np.sqrt(np.mean(err**2))),
        "paper_circle_max_m": float(err.max()),
    }


def training_wall_time_s(training: dict) -> float | None:
    """The wall time (s) an agent's training took, all stages of an agent trained in stages
    (``total_wall_time_s``), from its metadata's ``training`` record; None if not recorded."""
    return training.get("total_wall_time_s", training.get("wall_time_s"))


# an absolute path token (after a space, a backtick, "(" or the start): a run's output folder
_ABSOLUTE_PATH = re.compile(r"(?<![^\s`(])/(?:[\w.+-]+/)*([\w.+-]+)")


def portable_paths(text: str) -> str:
    """``text`` with every absolute path shown as ``runs/<its last part>``: the index records
    where a run wrote its output, not the folders of the machine it ran on."""
    return _ABSOLUTE_PATH.sub(r"runs/\1", text)


def write_index(directory: str | Path | None = None) -> Path:
    """Write ``README.md`` in ``directory``: a table of its agents and how each was trained."""
    directory = Path(directory) if directory is not None else PRETRAINED_DIR
    lines = [
        "# Shipped agents",
        "",
        "Generated by `agents.shipped.write_index()` from the JSON files here. Load with",
        "`agents.load_pretrained(algo, env_id, control_dt)`. RMS: the paper's circle (radius",
        "1 m, period 20 s, from rest) at the agent's control period. Commands as run, their",
        "absolute output folders shown as `runs/<name>`.",
        "",
        "| file | algo | env | control_dt (s) | steps | wall time (min) | seed | RMS (mm) "
        "| command |",
        "|---|---|---|---|---|---|---|---|---|",
    ]
    folders = [("", directory)] + [
        (f"seeds/{f.name}/", f) for f in sorted((directory / "seeds").glob("seed*"))
    ]
    notes = []
    for prefix, folder in folders:
        for algo, env_id, dt in available(folder):
            stem = file_stem(algo, env_id, dt)
            meta = json.loads((folder / f"{stem}.json").read_text())
            tr = meta.get("training") or {}
            ev = meta.get("evaluation") or {}
            rms = ev.get("paper_circle_rms_m")
            steps = str(tr.get("timesteps", "?"))
            best = tr.get("best_eval") or {}
            if tr.get("exported_model") == "best" and best.get("timesteps", 0) < tr.get(
                "timesteps", 0
            ):  # the exported policy is an earlier evaluation's best
                steps += f" (exported: best at {best['timesteps']})"
            wall = training_wall_time_s(tr)
            wall = float("nan") if wall is None else wall
            lines.append(
                f"| `{prefix}{stem}.pt` | {algo} | {env_id} | {dt:g} | "
                f"{steps} | {wall / 60:.1f} | "
                f"{tr.get('seed', '?')} | {'?' if rms is None else f'{1000 * rms:.1f}'} | "
                f"`{portable_paths(tr.get('command', '?'))}` |"
            )
            if tr.get("note"):
                notes.append(f"- `{prefix}{stem}.pt`: {portable_paths(tr['note'])}.")
    if notes:
        lines += ["", "Notes (`training.note` of the metadata):", "", *notes]
    lines += [
        "",
        "`seeds/seed<N>/`: agents of other training seeds with the same hyperparameters, for the",
        "benchmark's training-seed study (`studies.benchmark.seeds`); `load_pretrained(...,",
        "directory=agents.shipped.SEEDS_DIR / 'seed1')` loads one.",
    ]
    path = directory / "README.md"
    path.write_text("\n".join(lines) + "\n")
    return path
