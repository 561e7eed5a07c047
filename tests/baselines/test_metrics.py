"""Step, tracking and torque metrics against python-control and closed forms; the rollout helper."""

from __future__ import annotations

import math

import gymnasium as gym
import numpy as np
import pytest

import sphere_env  # noqa: F401  (registers the envs)
from baselines import rollout, step_metrics, summarize, torque_metrics, tracking_metrics
from sphere_env.trajectories import Line, Step

control = pytest.importorskip("control")


def _second_order(zeta, wn, t):
    sys = control.tf([wn**2], [1.0, 2 * zeta * wn, wn**2])
    return control.step_response(sys, t).outputs


@pytest.mark.parametrize(
    "sys_num, sys_den",
    [
        ([1.0], [1.0, 1.0, 1.0]),  # zeta 0.5, the paper's Kp = Kv = 1
        ([4.0], [1.0, 1.2, 4.0]),  # zeta 0.3
        ([1.0], [1.0, 3.0, 1.0]),  # overdamped
        ([-1.0, 1.0], [1.0, 2.0, 1.0]),  # non-minimum phase: undershoot
    ],
)
@pytest.mark.parametrize("gain", [1.0, -0.3])
def test_step_metrics_match_python_control(sys_num, sys_den, gain):
    t = np.linspace(0.0, 25.0, 5001)
    y = gain * control.step_response(control.tf(sys_num, sys_den), t).outputs
    ref = control.step_info(y, t, final_output=gain)
    got = step_metrics(t, y, final_value=gain)
    assert got["rise_time"] == pytest.approx(ref["RiseTime"], abs=1e-12)
    assert got["settling_time"] == pytest.approx(ref["SettlingTime"], abs=1e-12)
    assert got["overshoot"] == pytest.approx(ref["Overshoot"], abs=1e-9)
    assert got["undershoot"] == pytest.approx(ref["Undershoot"], abs=1e-9)
    assert got["peak_time"] == pytest.approx(ref["PeakTime"], abs=1e-12)


def test_step_metrics_shifted_step_and_closed_form_overshoot():
    t = np.linspace(0.0, 30.0, 30001)
    y = _second_order(0.5, 1.0, t)
    # overshoot of a second-order system: exp(-zeta pi / sqrt(1 - zeta^2)) = 16.303 %
    closed = 100 * math.exp(-0.5 * math.pi / math.sqrt(0.75))
    base = step_metrics(t, y, 1.0)
    assert base["overshoot"] == pytest.approx(closed, abs=1e-3)
    shifted = step_metrics(t, 2.0 - 0.2 * y, final_value=1.8, initial_value=2.0)
    for key in ("rise_time", "settling_time", "overshoot", "undershoot", "peak_time"):
        assert shifted[key] == pytest.approx(base[key], abs=1e-9)


def test_step_metrics_unsettled_and_bad_input():
    t = np.linspace(0, 1, 11)
    got = step_metrics(t, t * 0.5, final_value=1.0)
    assert math.isnan(got["settling_time"]) and math.isnan(got["rise_time"])
    with pytest.raises(ValueError, match="final_value - initial_value"):
        step_metrics(t, t, final_value=0.0)
    with pytest.raises(ValueError, match="same length"):
        step_metrics(t, t[:-1], final_value=1.0)


def test_tracking_and_torque_metrics_by_hand():
    ref = np.zeros((4, 2))
    pos = np.array([[3.0, 4.0], [0.0, 0.0], [0.0, 1.0], [1.0, 0.0]])
    got = tracking_metrics(pos, ref)
    assert got["max_error"] == pytest.approx(5.0)
    assert got["rms_error"] == pytest.approx(math.sqrt((25 + 0 + 1 + 1) / 4))
    tau = np.array([[2.5, 0.0], [1.0, -1.0], [0.0, -2.5], [0.0, 0.0]])
    got = torque_metrics(tau, dt=0.5, max_torque=2.5)
    assert got["peak_torque"] == 2.5
    assert got["effort"] == pytest.approx((6.25 + 1 + 1 + 6.25) * 0.5)
    assert got["saturated_fraction"] == pytest.approx(0.5)


def test_rollout_records_a_consistent_episode():
    env = gym.make("SphereRoll-v0", task=Line((0.1, 0.0)), control_dt=0.01, episode_time=0.5)
    rng = np.random.default_rng(0)
    seq = rng.uniform(-1.5, 1.5, (100, 2))
    calls = []

    def policy(obs):
        calls.append(obs)
        return seq[len(calls) - 1]

    rec = rollout(env, policy, seed=1, hold=5)
    assert rec["time"].shape == (51,) and rec["torque"].shape == (50, 2)
    np.testing.assert_allclose(rec["time"], np.arange(51) * 0.01, atol=1e-12)
    assert len(calls) == 10  # every 5 steps
    np.testing.assert_array_equal(rec["action"][:5], np.repeat(seq[:1], 5, axis=0))
    # saturation: torque = clip(action) * max_torque
    np.testing.assert_allclose(
        rec["torque"], np.clip(np.repeat(seq[:10], 5, axis=0), -1, 1) * 2.5, atol=1e-12
    )
    np.testing.assert_allclose(rec["reference"][:, 0], 0.1 * rec["time"], atol=1e-12)
    err = np.linalg.norm(rec["reference"] - rec["position"], axis=1)
    np.testing.assert_allclose(rec["tracking_error"], err, atol=1e-12)
    assert bool(rec["truncated"]) and not bool(rec["terminated"])
    summary = summarize(rec)
    assert summary["effort"] == pytest.approx(np.sum(rec["torque"] ** 2) * 0.01)
    with pytest.raises(ValueError, match="hold"):
        rollout(env, policy, hold=0)


def test_rollout_of_hold_equals_a_slower_env():
    # Holding the action for 10 steps of 1 ms is the env with control_dt = 10 ms.
    from baselines import LQR

    pol = LQR(0.01)
    fine = gym.make("SphereRoll-v1", task=Step((0.2, 0.1)), control_dt=0.001, episode_time=1.0)
    coarse = gym.make("SphereRoll-v1", task=Step((0.2, 0.1)), control_dt=0.01, episode_time=1.0)
    a = rollout(fine, pol, hold=10)
    b = rollout(coarse, pol)
    np.testing.assert_allclose(a["position"][::10], b["position"], atol=1e-12)
