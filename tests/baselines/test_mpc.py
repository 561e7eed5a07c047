"""baselines.MPC: the QP against an independent solve, the LQR where no bound is active, closed
loop on both models, batches, and argument checks."""

import copy

import gymnasium as gym
import numpy as np
import pytest

pytest.importorskip("osqp")
scipy_optimize = pytest.importorskip("scipy.optimize")

import sphere_env  # noqa: E402, F401
from baselines import LQR, MPC, rollout  # noqa: E402
from sphere_env.trajectories import PAPER_CIRCLE  # noqa: E402

MODELS = {"SphereRoll-v1": "rolling", "SphereRoll-v0": "paper"}


def _observations(n, scale, seed=0):
    """Observations of a robot near its reference: errors of order ``scale`` m."""
    env = gym.make("SphereRoll-v1", task="circle")
    rng = np.random.default_rng(seed)
    obs = []
    for _ in range(n):
        o, _ = env.reset(seed=int(rng.integers(1 << 30)))
        o = o.copy()
        o[:4] = rng.normal(scale=scale, size=4)  # position and velocity errors
        obs.append(o)
    return np.array(obs)


@pytest.mark.parametrize("model", ["rolling", "paper"])
@pytest.mark.parametrize("control_dt", [0.01, 0.1])
def test_without_active_bounds_the_first_move_is_the_lqr(model, control_dt):
    """Finite horizon + the Riccati cost-to-go = the infinite-horizon LQR (Bellman)."""
    weights = (300.0, 0.0, 5.0, 0.1)
    mpc = MPC(control_dt, model=model, state_weights=weights, torque_weight=1.0)
    lqr = LQR(control_dt, model=model, state_weights=weights, torque_weight=1.0)
    obs = _observations(20, 0.002)
    a_mpc, a_lqr = mpc.predict(obs)[0], lqr.predict(obs)[0]
    assert np.all(np.abs(a_lqr) < 0.9)  # no bound active
    np.testing.assert_allclose(a_mpc, a_lqr, atol=2e-5)


def _direct_cost(mpc, z0, v):
    """The MPC cost by simulating the linear model (no condensing)."""
    q = np.diag(mpc.state_weights)
    import scipy.linalg

    p = scipy.linalg.solve_discrete_are(mpc.a_d, mpc.b_d, q, np.array([[mpc.torque_weight]]))
    z, cost = z0, 0.0
    for k, vk in enumerate(v):
        cost += mpc.torque_weight * vk**2
        z = mpc.a_d @ z + mpc.b_d[:, 0] * vk
        cost += z @ (p if k == len(v) - 1 else q) @ z
    return cost


@pytest.mark.slow
def test_with_the_bound_active_it_solves_the_constrained_problem():
    """Large errors saturate the torque: the plan is the constrained optimum, found here
    independently by L-BFGS-B on the simulated cost."""
    mpc = MPC(0.1, horizon=15)
    obs = _observations(1, 0.3, seed=3)
    action = mpc.predict(obs[0])[0]
    assert np.max(np.abs(action)) == pytest.approx(1.0)  # the bound is active
    z0, tau_d = mpc.deviations(obs)
    limit = mpc.axis_model.max_torque
    plan = mpc._solvers[2][1]
    for axis in range(2):
        bounds = [(-limit - tau_d[0, axis], limit - tau_d[0, axis])] * mpc.horizon
        ref = scipy_optimize.minimize(
            lambda v, a=axis: _direct_cost(mpc, z0[0, a], v),
            np.zeros(mpc.horizon),
            method="L-BFGS-B",
            bounds=bounds,
            options={"ftol": 1e-14, "gtol": 1e-10, "maxiter": 10000},
        )
        got = _direct_cost(mpc, z0[0, axis], plan[axis])
        assert got == pytest.approx(ref.fun, rel=1e-5)
        np.testing.assert_allclose(plan[axis], ref.x, atol=2e-3)
        assert action[axis] * limit == pytest.approx(tau_d[0, axis] + plan[axis][0], abs=1e-6)


@pytest.mark.parametrize("env_id", MODELS)
@pytest.mark.parametrize("control_dt", [0.01, 0.1, 0.15])
def test_tracks_the_paper_circle_at_least_as_well_as_the_default_lqr(env_id, control_dt):
    model = MODELS[env_id]
    env = gym.make(env_id, task=PAPER_CIRCLE, control_dt=control_dt)

    def rms(policy):
        rec = rollout(env, policy, seed=0)
        assert not rec["nonfinite"]
        assert np.all(np.abs(rec["torque"]) <= 2.5 + 1e-9)
        err = np.linalg.norm(rec["position"] - rec["reference"], axis=1)
        return np.sqrt(np.mean(err**2))

    mpc = MPC(control_dt, model=model)
    assert rms(mpc) < rms(LQR(control_dt, model=model))
    assert mpc.solver_failures == 0


@pytest.mark.parametrize("control_dt", [0.1, 0.15])
def test_random_steps_on_the_printed_model_do_not_diverge(control_dt):
    venv = gym.make_vec("SphereRoll-v0", num_envs=6, task="step", control_dt=control_dt)
    obs, info = venv.reset(seed=list(range(6)))
    mpc, worst = MPC(control_dt, model="paper"), 0.0
    for _ in range(venv.max_steps):
        obs, _, _, _, info = venv.step(mpc.predict(obs)[0])
        worst = max(worst, float(np.max(info["tracking_error"])))
    assert worst < 0.6  # the steps are at most 0.5 m


def test_a_batch_gives_the_single_observations_actions():
    mpc = MPC(0.1)
    obs = _observations(5, 0.1, seed=1)
    batch = mpc.predict(obs)[0]
    single = np.array([MPC(0.1).predict(o)[0] for o in obs])
    np.testing.assert_allclose(batch, single, atol=1e-4)
    assert batch.shape == (5, 2) and batch.dtype == np.float32
    clone = copy.deepcopy(mpc)  # the OSQP objects are rebuilt, not copied
    np.testing.assert_allclose(clone.predict(obs)[0], batch, atol=1e-4)


def test_a_non_finite_observation_gives_a_finite_action():
    obs = _observations(1, 0.01)[0]
    obs[0] = np.nan
    mpc = MPC(0.1)
    action = mpc.predict(obs)[0]
    assert np.all(np.isfinite(action)) and mpc.solver_failures == 1


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"horizon": 0}, "horizon must be an integer >= 1"),
        ({"horizon": 2.5}, "horizon must be an integer >= 1"),
        ({"horizon": True}, "horizon must be an integer >= 1"),
        ({"tolerance": 0.0}, "tolerance must be in"),
        ({"torque_weight": -1.0}, "torque_weight must be in"),
        ({"state_weights": (1.0, 2.0)}, "state_weights must be 4 real numbers"),
        ({"model": "rigid"}, "model must be one of"),
    ],
)
def test_bad_arguments(kwargs, message):
    with pytest.raises(ValueError, match=message):
        MPC(0.1, **kwargs)
    with pytest.raises(ValueError, match="control_dt must be in"):
        MPC(-0.1)


def test_default_horizon_is_one_and_a_half_seconds_at_most_sixty_steps():
    assert MPC(0.1).horizon == 15 and MPC(0.15).horizon == 10 and MPC(0.001).horizon == 60
