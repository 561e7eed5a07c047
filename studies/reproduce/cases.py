"""The runs of the reproduction: the paper's cases and the same on the corrected model."""

from __future__ import annotations

import dataclasses
from collections.abc import Callable

import gymnasium as gym

from baselines import LQR, ComputedTorquePD, FuzzyPD
from sphere_env.dynamics import GROUND_SIGNS
from sphere_env.params import SphereParams
from sphere_env.rollout import rollout
from sphere_env.trajectories import PAPER_CIRCLE, Step

__all__ = ["Case", "build_cases", "run_case", "run_cases"]

BASE_DT = 0.001  # env control step; slower controllers by sample and hold
PERIODS = (0.001, 0.1, 0.15)  # the paper's sampling periods for curvilinear paths
LQR_PERIODS = (0.01, 0.1, 0.15)
R = SphereParams().radius  # the paper's robot
CIRCLE = PAPER_CIRCLE
V1_STEP_2D = (0.3, -0.2)  # LQR acceptance: a step of a few tens of cm in both axes


@dataclasses.dataclass
class Case:
    """One closed-loop run."""

    key: str
    group: str
    env_id: str
    controller: Callable[[], object]
    controller_name: str
    controller_model: str
    task: object
    period: float
    episode_time: float
    kind: str  # "step" or "circle"
    options: dict | None = None

    @property
    def plant(self) -> str:
        return "paper (v0)" if self.env_id == "SphereRoll-v0" else "rolling (v1)"


def _theta_step(model: str) -> Step:
    """A 1 rad step of theta: R along ground y (``y = sign_y R theta``)."""
    return Step((0.0, GROUND_SIGNS[model][1] * R))


def _matched_start(model: str) -> dict:
    """Start on the circle with the path's velocity (pendulums hanging, at rest relative)."""
    p, v, _ = CIRCLE(0.0)
    gx, gy = GROUND_SIGNS[model]
    theta, phi = p[1] / (gy * R), p[0] / (gx * R)
    dtheta, dphi = v[1] / (gy * R), v[0] / (gx * R)
    return {"initial_state": [theta, theta, phi, phi, dtheta, dtheta, dphi, dphi]}


def build_cases() -> list[Case]:
    cases: list[Case] = []
    v0, v1 = "SphereRoll-v0", "SphereRoll-v1"

    def pd(kp, kv, model="paper"):
        return lambda: ComputedTorquePD(kp, kv, model=model)

    # Figs. 8-11: PD step responses on the printed model, 1 ms sampling.
    gains = sorted(
        {(kp, 1.0) for kp in (0.5, 1.0, 2.0, 4.0)} | {(1.0, kv) for kv in (0.5, 0.8, 1.5, 2.0)}
    )
    for kp, kv in gains:
        cases.append(
            Case(
                f"v0_step_pd_kp{kp:g}_kv{kv:g}",
                "v0 step",
                v0,
                pd(kp, kv),
                f"PD Kp={kp:g} Kv={kv:g}",
                "paper",
                _theta_step("paper"),
                BASE_DT,
                15.0,
                "step",
            )
        )
    # Figs. 12-13: fuzzy PD.
    cases.append(
        Case(
            "v0_step_fuzzy",
            "v0 step",
            v0,
            FuzzyPD,
            "PD-fuzzy",
            "paper",
            _theta_step("paper"),
            BASE_DT,
            15.0,
            "step",
        )
    )
    # Figs. 14-19: the circle at three sampling periods, from rest (the env's start) and
    # started on the path at its velocity.
    for start, options in (("rest", None), ("matched", _matched_start("paper"))):
        for name, factory in (("pd", pd(1.0, 1.0)), ("fuzzy", FuzzyPD)):
            label = "PD Kp=1 Kv=1" if name == "pd" else "PD-fuzzy"
            for period in PERIODS:
                cases.append(
                    Case(
                        f"v0_circle_{start}_{name}_{period:g}",
                        f"v0 circle ({start})",
                        v0,
                        factory,
                        label,
                        "paper",
                        CIRCLE,
                        period,
                        20.0,
                        "circle",
                        options,
                    )
                )
    # The corrected model: the paper's controllers (with the corrected model, and as designed on
    # the printed model) and LQR.
    for name, factory, label, model in (
        ("pd", pd(1.0, 1.0, "rolling"), "PD Kp=1 Kv=1", "rolling"),
        ("fuzzy", lambda: FuzzyPD(model="rolling"), "PD-fuzzy", "rolling"),
        ("pd_printed", pd(1.0, 1.0, "paper"), "PD Kp=1 Kv=1", "paper"),
    ):
        cases.append(
            Case(
                f"v1_step_{name}",
                "v1 step",
                v1,
                factory,
                label,
                model,
                _theta_step("rolling"),
                BASE_DT,
                10.0,
                "step",
            )
        )
        for period in PERIODS:
            if name == "pd_printed" and period != BASE_DT:
                continue
            cases.append(
                Case(
                    f"v1_circle_{name}_{period:g}",
                    "v1 circle (rest)",
                    v1,
                    factory,
                    label,
                    model,
                    CIRCLE,
                    period,
                    20.0,
                    "circle",
                )
            )
    lqr_runs = (
        ("v1_step_lqr", "v1 step", _theta_step("rolling"), 10.0, "step"),
        ("v1_step2d_lqr", "v1 step, both axes", Step(V1_STEP_2D), 6.0, "step"),
        ("v1_circle_lqr", "v1 circle (rest)", CIRCLE, 20.0, "circle"),
    )
    for period in LQR_PERIODS:
        for key, group, task, seconds, kind in lqr_runs:
            cases.append(
                Case(f"{key}_{period:g}", group, v1, lambda p=period: LQR(p), "LQR", "rolling",
                     task, period, seconds, kind)
            )  # fmt: skip
    # LQR on the printed model, for comparison.
    for period in LQR_PERIODS:
        cases.append(
            Case(
                f"v0_circle_rest_lqr_{period:g}",
                "v0 circle (rest)",
                v0,
                lambda p=period: LQR(p, model="paper"),
                "LQR",
                "paper",
                CIRCLE,
                period,
                20.0,
                "circle",
            )
        )
    return cases


def run_case(case: Case) -> dict:
    env = gym.make(case.env_id, task=case.task, control_dt=BASE_DT, episode_time=case.episode_time)
    rec = rollout(
        env, case.controller(), seed=0, options=case.options, hold=round(case.period / BASE_DT)
    )
    env.close()
    return rec


def run_cases(cases, progress: bool = True) -> dict:
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is part of the [rl] extra
        tqdm = None
    out = {}
    it = tqdm(cases, desc="reproduce", unit="run") if (progress and tqdm) else cases
    for case in it:
        if tqdm and progress:
            it.set_postfix_str(case.key)
        out[case.key] = run_case(case)
    return out
