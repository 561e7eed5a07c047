"""The classical baselines as policies: the paper's claims (Sec. V) and the issue's acceptance.

Independent references: the model's own ``sphere_env.dynamics.accelerations`` (np.linalg.solve),
the closed-form and scipy solutions of ``e'' + Kv e' + Kp e = 0``, python-control's ``dlqr``,
a matrix-exponential zero-order hold and Stable-Baselines3's ``evaluate_policy``.
"""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest
import scipy.integrate
import scipy.linalg

import sphere_env
from baselines import LQR, ComputedTorquePD, FuzzyPD, rollout, step_metrics, summarize
from baselines.base import AxisModel
from sphere_env.dynamics import accelerations
from sphere_env.trajectories import Circle, Step

R = 0.2
# A 1 rad step of theta is 0.2 m along ground y: y = -R theta (printed model), +R theta (rolling).
PAPER_STEP = Step((0.0, -R))


def _run(env_id, policy, task, control_dt, episode_time, **kwargs):
    env = gym.make(env_id, task=task, control_dt=control_dt, episode_time=episode_time, **kwargs)
    return rollout(env, policy, seed=0)


@pytest.fixture(scope="module")
def paper_pd_step():
    return _run("SphereRoll-v0", ComputedTorquePD(1.0, 1.0), PAPER_STEP, 0.001, 14.0)


@pytest.fixture(scope="module")
def paper_fuzzy_step():
    return _run("SphereRoll-v0", FuzzyPD(), PAPER_STEP, 0.001, 14.0)


def _theta_step(rec):
    return step_metrics(rec["time"], rec["position"][:, 1], final_value=-R)


# -- computed-torque PD ------------------------------------------------------------------------
@pytest.mark.parametrize("model", ["paper", "rolling"])
def test_pd_linearizes_the_rolling_angles_exactly(model):
    """With a matching model, dd q1 = dd q1_d + Kv de + Kp e at any state (eq. 42)."""
    big = sphere_env.SphereParams(max_torque=1e4)  # so that nothing saturates
    kp, kv = 1.7, 0.6
    ctl = ComputedTorquePD(kp, kv, params=big, model=model)
    env = sphere_env.SphereRollEnv(task="circle", params=big, model=model)
    traj = Circle(0.7, 9.0, center=(0.3, -0.2), phase=0.4)
    rng = np.random.default_rng(1)
    gx, gy = (1.0, -1.0) if model == "paper" else (-1.0, 1.0)
    p0, v0, a0 = traj(0.0)
    for _ in range(30):
        q = rng.uniform(-2, 2, 4)
        q[[1, 3]] = q[[0, 2]] + rng.uniform(-0.6, 0.6, 2)  # pendulums within 0.6 rad of down
        qd = rng.uniform(-3, 3, 4)
        state = np.concatenate([q, qd])
        obs, _ = env.reset(options={"initial_state": state, "trajectory": traj})
        tau = ctl.predict(obs)[0].astype(float) * big.max_torque
        qdd = accelerations(state, tau, big, model)
        for axis, (q_i, sign, g) in enumerate(((0, gy, 1), (2, gx, 0))):
            e = p0[g] / (sign * R) - q[q_i]
            de = v0[g] / (sign * R) - qd[q_i]
            wanted = a0[g] / (sign * R) + kv * de + kp * e
            assert qdd[q_i] == pytest.approx(wanted, abs=2e-4 * (1 + abs(wanted))), axis


def test_pd_step_follows_the_closed_form_error_dynamics(paper_pd_step):
    rec = paper_pd_step
    t = rec["time"]
    err = 1.0 - rec["position"][:, 1] / -R  # theta error, rad
    w = math.sqrt(3.0) / 2.0  # e'' + e' + e = 0, e(0) = 1, e'(0) = 0
    closed = np.exp(-t / 2) * (np.cos(w * t) + np.sin(w * t) / (2 * w))
    assert np.max(np.abs(err - closed)) < 2e-3


def test_pd_other_gains_follow_scipy_solution():
    kp, kv = 2.0, 0.8
    rec = _run("SphereRoll-v0", ComputedTorquePD(kp, kv), PAPER_STEP, 0.001, 6.0)
    sol = scipy.integrate.solve_ivp(
        lambda _, z: [z[1], -kv * z[1] - kp * z[0]],
        (0, 6),
        [1.0, 0.0],
        t_eval=rec["time"],
        rtol=1e-10,
        atol=1e-12,
    )
    err = 1.0 - rec["position"][:, 1] / -R
    assert np.max(np.abs(err - sol.y[0])) < 3e-3


def test_pd_paper_step_acceptance(paper_pd_step):
    """Issue 3: overshoot 16.3 +- 0.5 %, settling 8.1 +- 0.3 s, no motion of the other axis."""
    m = _theta_step(paper_pd_step)
    assert m["overshoot"] == pytest.approx(16.3, abs=0.5)
    assert m["settling_time"] == pytest.approx(8.1, abs=0.3)
    assert np.max(np.abs(paper_pd_step["position"][:, 0])) < 1e-12
    assert np.max(np.abs(paper_pd_step["torque"][:, 1])) < 1e-12
    assert summarize(paper_pd_step)["peak_torque"] < 2.5


def test_fuzzy_beats_pd_on_the_paper_step(paper_pd_step, paper_fuzzy_step):
    """Paper Sec. V: smaller rise time, overshoot and settling time; settles under 7 s."""
    pd, fz = _theta_step(paper_pd_step), _theta_step(paper_fuzzy_step)
    assert fz["rise_time"] < pd["rise_time"]
    assert fz["overshoot"] < pd["overshoot"]
    assert fz["settling_time"] < pd["settling_time"]
    assert fz["settling_time"] < 7.0
    torque = summarize(paper_fuzzy_step)
    assert torque["peak_torque"] <= 2.5 and torque["saturated_fraction"] == 0.0
    assert np.max(np.abs(paper_fuzzy_step["position"][:, 0])) < 1e-12


def _circle_rms(policy, period, model="paper"):
    env_id = "SphereRoll-v0" if model == "paper" else "SphereRoll-v1"
    env = gym.make(env_id, task=Circle(1.0, 20.0), control_dt=0.001, episode_time=20.0)
    return summarize(rollout(env, policy, hold=round(period / 0.001)))["rms_error"]


def test_circle_error_grows_with_sampling_period_and_fuzzy_is_no_worse():
    """Paper Sec. V.B, on SphereRoll-v0: error grows with the period; fuzzy <= PD at each."""
    periods = (0.001, 0.1, 0.15)
    pd = [_circle_rms(ComputedTorquePD(), p) for p in periods]
    fz = [_circle_rms(FuzzyPD(), p) for p in periods]
    assert pd[0] < pd[1] < pd[2]
    assert fz[0] < fz[1] < fz[2]
    assert all(f <= p for f, p in zip(fz, pd, strict=True))


def test_singular_pendulum_gives_a_continuous_bounded_torque():
    """Rolling model: a = (d - b c)/det vanishes at c = d/b (60 deg): no NaN, no spike."""
    big = sphere_env.SphereParams(max_torque=1e6)
    ctl = ComputedTorquePD(params=big, model="rolling")
    m = AxisModel(big, "rolling")
    singular = math.acos(m.d / m.b)
    ang = np.linspace(singular - 0.05, singular + 0.05, 2001)
    obs = np.zeros((ang.size, 14), dtype=np.float32)
    obs[:, 1] = 0.05  # an error, so the wanted acceleration is not zero
    obs[:, 8], obs[:, 9] = np.sin(ang), np.cos(ang)
    obs[:, 10], obs[:, 11] = np.sin(ang), np.cos(ang)
    tau = ctl.predict(obs)[0].astype(float) * big.max_torque
    assert np.all(np.isfinite(tau))
    assert np.max(np.abs(np.diff(tau[:, 0]))) < 0.02 * np.max(np.abs(tau[:, 0]))
    # the plain quotient would spike there
    s, c = np.sin(ang), np.cos(ang)
    n_a, det, n_h = m.linearizing_terms(s, c, 0.0)
    naive = ((0.05 / R) * det + n_h) / n_a
    assert np.max(np.abs(naive)) > 50 * np.max(np.abs(tau[:, 0]))


def test_paper_controllers_run_away_on_the_corrected_model():
    """docs/background/model.md: on v1 the linearized theta is exact but the pendulum's internal
    dynamics (d - b) dd delta = -mp g l delta are unstable (d - b < 0), so PD and fuzzy diverge."""
    m = AxisModel(None, "rolling")
    assert m.d - m.b < 0  # unstable zero dynamics
    singular = math.acos(m.d / m.b)  # 60 deg: a = (d - b c) / det M = 0
    for ctl in (ComputedTorquePD(model="rolling"), FuzzyPD(model="rolling")):
        rec = _run("SphereRoll-v1", ctl, Step((0.0, R)), 0.001, 10.0)
        assert not bool(rec["nonfinite"])
        pend = np.abs(rec["q"][:, 1] - rec["q"][:, 0])
        assert np.max(pend[rec["time"] < 0.5]) > singular  # swings through the singularity
        assert rec["tracking_error"][-1] > 1.0  # and never settles at the target
        assert summarize(rec)["saturated_fraction"] > 0.3
        # ...although the rolling angle follows e'' + e' + e = 0 until the torque saturates
        exact = np.flatnonzero(np.abs(rec["torque"][:, 0]) >= 2.5 * (1 - 1e-9))[0]
        assert rec["time"][exact] > 0.1
        t = rec["time"][:exact]
        if isinstance(ctl, FuzzyPD):
            continue
        w = math.sqrt(3.0) / 2.0
        closed = np.exp(-t / 2) * (np.cos(w * t) + np.sin(w * t) / (2 * w))
        assert np.max(np.abs(1.0 - rec["position"][:exact, 1] / R - closed)) < 1e-3


# -- LQR ----------------------------------------------------------------------------------------
def test_lqr_gain_matches_python_control_and_an_independent_zoh():
    control = pytest.importorskip("control")
    for model in ("rolling", "paper"):
        for dt in (0.01, 0.15):
            ctl = LQR(dt, model=model)
            a_c, b_c, _ = AxisModel(None, model).linearized()
            aug = np.zeros((5, 5))
            aug[:4, :4], aug[:4, 4:] = a_c, b_c
            phi = scipy.linalg.expm(aug * dt)
            np.testing.assert_allclose(ctl.a_d, phi[:4, :4], atol=1e-10)
            np.testing.assert_allclose(ctl.b_d, phi[:4, 4:], atol=1e-10)
            k, _, poles = control.dlqr(
                phi[:4, :4], phi[:4, 4:], np.diag(ctl.state_weights), ctl.torque_weight
            )
            np.testing.assert_allclose(ctl.gain, np.ravel(k), rtol=1e-6)
            assert np.all(np.abs(poles) < 1)


def test_linearized_zeros_explain_the_internal_dynamics():
    """theta / tau zeros: +-sqrt(mp g l / (b - d)) (real: non-minimum phase) on the corrected
    model, +-7.0i (undamped pendulum) on the printed one."""
    signal = pytest.importorskip("scipy.signal")
    out = np.array([[1.0, 0.0, 0.0, 0.0]])
    zeros = {}
    for model in ("rolling", "paper"):
        a_c, b_c, _ = AxisModel(None, model).linearized()
        with warnings.catch_warnings():  # the leading numerator coefficients are ~1e-16
            warnings.simplefilter("ignore", signal.BadCoefficients)
            zpk = signal.ss2zpk(a_c, b_c, out, np.zeros((1, 1)))
        zeros[model] = np.sort_complex(zpk[0])
    m = AxisModel(None, "rolling")
    rhp = math.sqrt(m.mgl / (m.b - m.d))
    np.testing.assert_allclose(zeros["rolling"], [-rhp, rhp], atol=1e-6)
    np.testing.assert_allclose(np.abs(zeros["paper"].imag), 7.004, atol=1e-3)
    np.testing.assert_allclose(zeros["paper"].real, 0.0, atol=1e-6)


def test_linearized_rolling_model_has_the_documented_eigenvalues():
    a_c, _, _ = AxisModel(None, "rolling").linearized()
    eig = np.sort_complex(np.linalg.eigvals(a_c))
    np.testing.assert_allclose(np.abs(eig.imag).max(), 11.17, atol=0.01)  # docs/background/model.md
    np.testing.assert_allclose(eig.real, 0.0, atol=1e-6)  # a double zero (free rolling)
    assert np.sum(np.abs(eig) < 1e-6) == 2


@pytest.mark.parametrize("control_dt", [0.01, 0.1, 0.15])
def test_lqr_settles_a_step_in_both_axes_on_v1(control_dt):
    """Issue 3: within 2.5 s, overshoot < 5 %, torque within the limit, both axes."""
    target = (0.3, -0.2)
    rec = _run("SphereRoll-v1", LQR(control_dt), Step(target), control_dt, 4.0)
    for axis in (0, 1):
        m = step_metrics(rec["time"], rec["position"][:, axis], final_value=target[axis])
        assert m["settling_time"] < 2.5
        assert m["overshoot"] < 5.0
    torque = summarize(rec)
    assert torque["peak_torque"] <= 2.5 and torque["saturated_fraction"] == 0.0


@pytest.mark.parametrize("control_dt", [0.01, 0.15])
def test_lqr_tracks_the_circle_on_v1(control_dt):
    env = gym.make("SphereRoll-v1", task=Circle(1.0, 20.0), control_dt=control_dt)
    rec = rollout(env, LQR(control_dt))
    assert summarize(rec)["rms_error"] < 0.03
    late = rec["time"] > 5.0
    assert np.max(rec["tracking_error"][late]) < 0.01


# -- the policy interface -----------------------------------------------------------------------
def _controllers():
    return [ComputedTorquePD(), FuzzyPD(model="rolling"), LQR(0.01), LQR(0.1, model="paper")]


def test_batched_predict_equals_single_predict():
    venv = gym.make_vec("SphereRoll-v1", num_envs=16, task="circle")
    obs, _ = venv.reset(seed=5)
    batches = [obs]
    rng = np.random.default_rng(2)
    for _ in range(30):
        obs, *_ = venv.step(rng.uniform(-1, 1, (16, 2)).astype(np.float32))
        batches.append(obs)
    obs = np.concatenate(batches)
    for ctl in _controllers():
        batch, state = ctl.predict(obs)
        assert state is None and batch.dtype == np.float32 and batch.shape == obs.shape[:1] + (2,)
        single = np.stack([ctl.predict(o)[0] for o in obs])
        np.testing.assert_array_equal(batch, single)
        assert np.all(np.abs(batch) <= 1.0)


def test_predict_rejects_a_wrong_shape():
    with pytest.raises(ValueError, match="observation must have shape"):
        ComputedTorquePD().predict(np.zeros(13))


def test_policies_work_with_sb3_evaluate_policy():
    evaluation = pytest.importorskip("stable_baselines3.common.evaluation")
    from stable_baselines3.common.monitor import Monitor

    for ctl, env_id in ((LQR(0.02), "SphereRoll-v1"), (FuzzyPD(), "SphereRoll-v0")):
        kwargs = dict(task=Step((0.2, 0.1)), control_dt=0.02, episode_time=2.0)
        rewards, lengths = evaluation.evaluate_policy(
            ctl,
            Monitor(gym.make(env_id, **kwargs)),
            n_eval_episodes=2,
            return_episode_rewards=True,
        )
        mine = rollout(gym.make(env_id, **kwargs), ctl, seed=0)
        assert lengths == [100, 100]
        np.testing.assert_allclose(rewards, mine["reward"].sum(), rtol=1e-5)


@pytest.mark.parametrize(
    "plant, controller",
    [
        ("SphereRoll-v1", LQR(0.01, params={"pendulum_mass": 2.6, "pendulum_length": 0.09})),
        ("SphereRoll-v1", LQR(0.01, model="paper")),
        ("SphereRoll-v1", ComputedTorquePD(model="paper")),
        ("SphereRoll-v0", ComputedTorquePD(params={"sphere_mass": 4.0, "radius": 0.25})),
        ("SphereRoll-v0", FuzzyPD(model="rolling")),
        ("SphereRoll-v0", FuzzyPD(params={"pendulum_mass": 1.0})),
    ],
)
def test_mismatched_model_runs_stay_finite(plant, controller):
    """A controller on the wrong model may track badly, but the plant's integration never
    breaks down: the episode runs to its time limit."""
    env = gym.make(plant, task=Circle(1.0, 20.0), control_dt=0.01, episode_time=5.0)
    rec = rollout(env, controller)
    assert bool(rec["truncated"]) and not bool(rec["terminated"]) and not bool(rec["nonfinite"])
    assert len(rec["time"]) == 501


def test_mismatched_lqr_still_settles():
    rec = _run(
        "SphereRoll-v1", LQR(0.01, params={"pendulum_mass": 2.4}), Step((0.2, 0.0)), 0.01, 5.0
    )
    assert rec["tracking_error"][-1] < 0.01


@pytest.mark.parametrize(
    "make, match",
    [
        (lambda: ComputedTorquePD(kp=0.0), r"kp must be in \(0, inf\)"),
        (lambda: ComputedTorquePD(kv=-1.0), r"kv must be in \(0, inf\)"),
        (lambda: ComputedTorquePD(kp=float("nan")), r"kp must be in \(0, inf\)"),
        (lambda: ComputedTorquePD(kp="fast"), r"kp must be a real number in \(0, inf\)"),
        (lambda: ComputedTorquePD(singular_tol=1.5), r"singular_tol must be in \(0, 1\)"),
        (lambda: ComputedTorquePD(model="exact"), r"model must be one of \('paper', 'rolling'\)"),
        (lambda: ComputedTorquePD(params={"mass": 1}), "params has unknown field"),
        (lambda: FuzzyPD(output_gain=0), r"output_gain must be in \(0, inf\)"),
        (lambda: FuzzyPD(error_gain=-2), r"error_gain must be in \(0, inf\)"),
        (lambda: FuzzyPD(rate_gain=math.inf), r"rate_gain must be in \(0, inf\)"),
        (lambda: FuzzyPD(surface_points=100), "surface_points must be an integer 6 k"),
        (lambda: LQR(0.0), r"control_dt must be in \(0, inf\)"),
        (lambda: LQR(None), r"control_dt must be a real number in \(0, inf\)"),
        (lambda: LQR(0.01, torque_weight=0), r"torque_weight must be in \(0, inf\)"),
        (lambda: LQR(0.01, state_weights=(1, 2, 3)), r"state_weights must be 4 real numbers"),
        (lambda: LQR(0.01, state_weights=(1, -1, 0, 0)), r"state_weights must be 4 .*\[0, inf\)"),
        (lambda: LQR(0.01, model="robot"), "model must be one of"),
    ],
)
def test_bad_constructor_input_raises_value_error(make, match):
    with pytest.raises(ValueError, match=match):
        make()
