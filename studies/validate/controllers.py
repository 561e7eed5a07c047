"""The classical baselines on their design model and on the 3D robot (closed loop)."""

from __future__ import annotations

import baselines
from sphere_env.params import SphereParams
from sphere_env.registration import decoupled_model
from sphere_env.robot3d import SphereRoll3DEnv
from sphere_env.sphere_roll import SphereRollEnv
from sphere_env.trajectories import PAPER_CIRCLE, Step

from ..common.policies import make_policy
from .open_loop import CONTROL_DT

__all__ = ["controller_study"]


def controller_study(params: SphereParams | None = None, pretrained_dir=None):
    """The baselines on their design model and on the 3D robot (closed loop).

    Each classical controller runs on the decoupled env of the model it was designed on, on
    SphereRoll-v1, on SphereRoll3D-v0 (ground frame) and SphereRoll3D-v1 (heading frame),
    through ``baselines.rollout``, on two paths that use both axes: a diagonal step to
    (0.2, 0.2) m (10 s) and the paper's circle (radius 1 m, period 20 s, started at rest on it).
    The 3D path follower and the PPO agent trained on SphereRoll3D-v1 (at its own control
    period, its action held over the steps of this study's) run on SphereRoll3D-v1 only.
    """
    params = params or SphereParams()
    everywhere = ("design", "v1", "3d", "3d_v1")
    # (label, the env of its design model, where it runs, its name in the policy table)
    controllers = [
        ("LQR (rolling model)", "SphereRoll-v1", everywhere, "LQR"),
        ("computed-torque PD (printed model)", "SphereRoll-v0", everywhere, "CT-paper"),
        ("fuzzy PD (printed model)", "SphereRoll-v0", everywhere, "FuzzyPD"),
        ("path follower (3D)", "SphereRoll3D-v1", ("3d_v1",), "Follower3D"),
    ]
    # the agent at its own control period, its action held over this study's steps
    agent_dt = 0.1
    if make_policy("PPO-3D", "SphereRoll3D-v1", agent_dt, pretrained_dir=pretrained_dir):
        controllers.append(
            ("PPO fine-tuned on SphereRoll3D-v1", "SphereRoll3D-v1", ("3d_v1",), "PPO-3D")
        )
    tasks = [
        ("step to (0.2, 0.2) m, 10 s", Step((0.2, 0.2)), 10.0),
        ("circle r 1 m, T 20 s", PAPER_CIRCLE, 20.0),
    ]
    rows = []
    for label, design_env, where, name in controllers:
        model = decoupled_model(design_env)
        period = agent_dt if name == "PPO-3D" else CONTROL_DT
        for task_label, task, seconds in tasks:
            row = {"controller": label, "task": task_label}
            kwargs = {
                "task": task,
                "control_dt": CONTROL_DT,
                "episode_time": seconds,
                "params": params,
            }
            for env_name in everywhere:
                if env_name not in where:
                    for key in ("rms_m", "final_m", "end"):
                        row[f"{env_name}_{key}"] = "-"
                    continue
                policy = make_policy(
                    name, design_env, period, params, pretrained_dir=pretrained_dir
                )
                hold = max(1, round(period / CONTROL_DT))
                env = _study_env(env_name, model, kwargs)
                rec = baselines.rollout(env, policy, seed=0, hold=hold)
                metrics = baselines.tracking_metrics(rec["position"], rec["reference"])
                row[f"{env_name}_rms_m"] = metrics["rms_error"]
                row[f"{env_name}_final_m"] = float(rec["tracking_error"][-1])
                row[f"{env_name}_end"] = (
                    f"unstable, ended at {rec['time'][-1]:.2f} s"
                    if bool(rec["nonfinite"])
                    else "ran to the end"
                )
            rows.append(row)
    return rows


def _study_env(name: str, model: str | None, kwargs: dict):
    if name == "design":
        return SphereRollEnv(model=model, **kwargs)
    if name == "v1":
        return SphereRollEnv(model="rolling", **kwargs)
    return SphereRoll3DEnv(frame="heading" if name == "3d_v1" else "ground", **kwargs)
