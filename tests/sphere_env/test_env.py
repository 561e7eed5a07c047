"""SphereRollEnv: Gymnasium API, checkers, determinism, saturation and bad input."""

from __future__ import annotations

import math
import pickle
import subprocess
import sys
import warnings

import gymnasium as gym
import numpy as np
import pytest
from gymnasium.utils.env_checker import check_env as gym_check_env

import sphere_env
from sphere_env import Obs, SphereParams, SphereRollEnv
from sphere_env.dynamics import rk4_step
from sphere_env.trajectories import Circle, Line, Step

IDS = ("SphereRoll-v0", "SphereRoll-v1")
TASKS = ("step", "line", "circle")
CONTROL_DTS = (0.001, 0.01, 0.1, 0.15)


@pytest.mark.parametrize("env_id", IDS)
@pytest.mark.parametrize("task", TASKS)
@pytest.mark.parametrize("control_dt", CONTROL_DTS)
def test_checkers_pass_without_warning(env_id, task, control_dt):
    from stable_baselines3.common.env_checker import check_env as sb3_check_env

    env = gym.make(env_id, task=task, control_dt=control_dt)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        gym_check_env(env.unwrapped)
        sb3_check_env(env.unwrapped, warn=True)
        env.close()


@pytest.mark.parametrize("env_id", ["SphereRoll-v0", "SphereRoll3D-v0", "SphereRoll3D-v1"])
def test_make_older_version_does_not_warn(env_id):
    """The package silences Gymnasium's "out of date" notice for the ids kept next to a newer
    version, and only that: in a fresh interpreter showing every DeprecationWarning, making
    the id prints none, while the same make without the package's filter does (so the check
    can see the notice)."""
    code = (
        "import warnings, gymnasium as gym, sphere_env\n"
        "with warnings.catch_warnings(record=True) as kept:\n"
        f"    gym.make({env_id!r})\n"
        "warnings.filters[:] = [f for f in warnings.filters if 'SphereRoll' not in str(f[1])]\n"
        "with warnings.catch_warnings(record=True) as unfiltered:\n"
        f"    gym.make({env_id!r})\n"
        "print(sum('out of date' in str(w.message) for w in kept),"
        " sum('out of date' in str(w.message) for w in unfiltered))\n"
    )
    result = subprocess.run(
        [sys.executable, "-W", "always::DeprecationWarning", "-c", code],
        capture_output=True,
        text=True,
        check=True,
    )
    assert result.stdout.split() == ["0", "1"]


def test_make_without_prior_import():
    env = gym.make("sphere_env:SphereRoll-v1")
    assert isinstance(env.unwrapped, SphereRollEnv)
    assert env.unwrapped.model == "rolling"
    assert gym.make("SphereRoll-v0").unwrapped.model == "paper"


def test_start_at_rest_on_the_path_and_info_keys():
    env = gym.make("SphereRoll-v1", task=Circle(1.0, 20.0, center=(-1.0, 0.0)))
    obs, info = env.reset(seed=0)
    assert set(info) >= {"time", "q", "qd", "position", "reference", "tracking_error", "torque"}
    np.testing.assert_allclose(info["position"], [0.0, 0.0], atol=1e-15)
    np.testing.assert_allclose(info["reference"], [0.0, 0.0], atol=1e-15)
    np.testing.assert_array_equal(info["qd"], 0.0)
    assert obs[Obs.COS_ALPHA_REL] == 1.0 and obs[Obs.COS_BETA_REL] == 1.0
    # the circle's velocity at t = 0 is tangential: 2 pi / 20 m/s along +y
    np.testing.assert_allclose(obs[Obs.VEL_ERROR], [0.0, 2 * math.pi / 20], atol=1e-6)
    obs, reward, terminated, truncated, info = env.step(np.zeros(2))
    assert info["time"] == pytest.approx(0.01)
    assert reward == pytest.approx(-0.01 * info["tracking_error"])


@pytest.mark.parametrize("model,sign_y", [("paper", -1.0), ("rolling", 1.0)])
def test_ground_mapping(model, sign_y):
    env = SphereRollEnv(model=model, task=Step((0.3, 0.2), start=(0.1, 0.2)))
    obs, info = env.reset(seed=0)
    r = env.params.radius
    np.testing.assert_allclose(
        info["q"],
        [0.2 / (sign_y * r), 0.2 / (sign_y * r), -0.1 / (sign_y * r), -0.1 / (sign_y * r)],
    )
    obs, info = env.reset(options={"initial_state": [0.5, 0.5, 0.25, 0.25, 1, 1, 2, 2]})
    np.testing.assert_allclose(info["position"], [-sign_y * r * 0.25, sign_y * r * 0.5])
    np.testing.assert_allclose(obs[Obs.VELOCITY], [-sign_y * r * 2, sign_y * r * 1], rtol=1e-6)


@pytest.mark.parametrize("model", ["paper", "rolling"])
def test_step_matches_dynamics_with_zero_order_hold(model):
    env = SphereRollEnv(model=model, control_dt=0.05, physics_dt=0.005)
    env.reset(seed=3)
    state = env.state
    action = np.array([0.3, -0.7])
    env.step(action)
    expected = rk4_step(state, action * 2.5, 0.005, 10, model=model)
    np.testing.assert_array_equal(env.state, expected)


def test_saturation_acts_as_the_bound():
    a, b = SphereRollEnv(task="line"), SphereRollEnv(task="line")
    a.reset(seed=5)
    b.reset(seed=5)
    _, _, _, _, info_a = a.step(np.array([7.0, -3.0]))
    _, _, _, _, info_b = b.step(np.array([1.0, -1.0]))
    np.testing.assert_array_equal(a.state, b.state)
    np.testing.assert_array_equal(info_a["torque"], [2.5, -2.5])


@pytest.mark.parametrize("env_id", IDS)
def test_determinism_same_seed(env_id):
    runs = []
    for _ in range(2):
        env = gym.make(env_id, task="circle")
        obs, _ = env.reset(seed=123)
        env.action_space.seed(9)
        trace = [obs]
        for _ in range(50):
            obs, reward, *_ = env.step(env.action_space.sample())
            trace.append(np.append(obs, reward))
        runs.append(np.concatenate(trace))
    np.testing.assert_array_equal(runs[0], runs[1])
    # a different seed draws a different circle
    env = gym.make(env_id, task="circle")
    assert not np.array_equal(env.reset(seed=124)[0], runs[0][:14])


def test_pickle_round_trip():
    env = SphereRollEnv(task="circle", model="rolling")
    env.reset(seed=1)
    for _ in range(5):
        env.step(np.array([0.2, 0.1]))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(5):
        out_a = env.step(np.array([-0.4, 0.3]))
        out_b = clone.step(np.array([-0.4, 0.3]))
        np.testing.assert_array_equal(out_a[0], out_b[0])
        assert out_a[1] == out_b[1]
    assert env.reset()[0].tolist() == clone.reset()[0].tolist()  # the generator was copied too


def test_truncation_and_default_episode_times():
    assert SphereRollEnv(task="circle").max_steps == 2000
    assert SphereRollEnv(task="step").max_steps == 1000
    env = SphereRollEnv(task="line", control_dt=0.15, episode_time=1.0)
    assert env.max_steps == 7  # rounded up to whole control steps
    env.reset(seed=0)
    flags = [env.step(np.zeros(2))[3] for _ in range(7)]
    assert flags == [False] * 6 + [True]


def test_custom_callable_trajectory_and_per_episode_option():
    def figure_eight(t):
        w = 2 * math.pi / 10
        pos = np.array([math.sin(w * t), math.sin(w * t) * math.cos(w * t)])
        vel = np.array([w * math.cos(w * t), w * math.cos(2 * w * t)])
        acc = np.array([-w * w * math.sin(w * t), -2 * w * w * math.sin(2 * w * t)])
        return pos, vel, acc

    env = SphereRollEnv(task=figure_eight)
    _, info = env.reset(seed=0)
    assert env.max_steps == 1000
    for _ in range(10):
        _, _, _, _, info = env.step(np.zeros(2))
    np.testing.assert_allclose(info["reference"], figure_eight(0.1)[0])
    # a Line for one episode only, then back to the task
    _, info = env.reset(options={"trajectory": Line((0.1, 0.0), start=(1.0, 2.0))})
    np.testing.assert_allclose(info["position"], [1.0, 2.0], atol=1e-15)
    assert env.reset()[1]["reference"].tolist() == [0.0, 0.0]


def test_nonfinite_integration_terminates_with_finite_output():
    env = SphereRollEnv(model="rolling")
    env.reset(seed=0, options={"initial_state": [0, 0, 0, 0, 1e160, -1e160, 0, 0]})
    before = env.state
    obs, reward, terminated, truncated, info = env.step(np.zeros(2))
    assert terminated and info["nonfinite"]
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)
    np.testing.assert_array_equal(env.state, before)  # kept at its last finite value
    assert env.observation_space.contains(obs)


def test_observation_noise_is_seeded_and_clipped():
    a = SphereRollEnv(observation_noise=0.05)
    b = SphereRollEnv(observation_noise=0.05)
    clean = SphereRollEnv()
    oa, ob, oc = a.reset(seed=4)[0], b.reset(seed=4)[0], clean.reset(seed=4)[0]
    np.testing.assert_array_equal(oa, ob)
    assert 0.0 < np.std(oa - oc) < 0.2
    assert a.observation_space.contains(oa)


def test_disturbance_torque_adds_to_motor_torque():
    a = SphereRollEnv(disturbance_torque=(0.1, -0.2))
    b = SphereRollEnv()
    a.reset(seed=0)
    b.reset(seed=0)
    a.step(np.zeros(2))
    _, _, _, _, info = b.step(np.array([0.1, -0.2]) / 2.5)
    np.testing.assert_allclose(a.state, b.state, rtol=1e-14, atol=1e-15)


def test_params_as_dict_and_render_fps():
    env = gym.make("SphereRoll-v1", params={"sphere_mass": 3.6}, control_dt=0.1)
    assert env.unwrapped.params == SphereParams(sphere_mass=3.6)
    assert env.unwrapped.metadata["render_fps"] == 10


# -- bad input ---------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "kwargs,match",
    [
        ({"task": "spiral"}, "task"),
        ({"task": 3}, "task"),
        ({"model": "exact"}, "model"),
        ({"control_dt": 0.0}, "control_dt"),
        ({"control_dt": -0.1}, "control_dt"),
        ({"physics_dt": float("nan")}, "physics_dt"),
        ({"episode_time": 0}, "episode_time"),
        ({"control_dt": 0.0105}, "whole multiple"),
        ({"control_dt": 0.0005}, "whole multiple"),
        ({"params": {"radius": -1.0}}, "radius"),
        ({"params": {"mass": 1.0}}, "unknown field"),
        ({"render_mode": "ascii"}, "render_mode"),
        ({"effort_weight": -1.0}, "effort_weight"),
        ({"disturbance_torque": (0.0,)}, "disturbance_torque"),
        ({"observation_noise": float("inf")}, "observation_noise"),
    ],
)
def test_bad_constructor_arguments(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SphereRollEnv(**kwargs)


@pytest.mark.parametrize(
    "field,value",
    [
        ("sphere_mass", 0.0),
        ("pendulum_mass", -2.0),
        ("radius", float("inf")),
        ("pendulum_length", 0.2),
        ("pendulum_length", 0.3),
        ("gravity", float("nan")),
        ("max_torque", 0.0),
        ("sphere_mass", "3"),
    ],
)
def test_bad_params(field, value):
    with pytest.raises(ValueError, match=field):
        SphereParams(**{field: value})


def test_derived_inertias_eq21():
    p = SphereParams()
    assert p.sphere_inertia == pytest.approx(0.08)
    assert p.pendulum_inertia == pytest.approx(0.00375)


@pytest.mark.parametrize(
    "action", [np.zeros(3), np.zeros((1, 2)), np.array([np.nan, 0.0]), np.array([0.0, np.inf]), 0.5]
)
def test_bad_action_leaves_state_unchanged(action):
    env = SphereRollEnv(task="circle")
    env.reset(seed=0)
    env.step(np.array([0.5, 0.5]))
    before, t_before = env.state, env.time
    with pytest.raises(ValueError, match="action"):
        env.step(action)
    np.testing.assert_array_equal(env.state, before)
    assert env.time == t_before
    env.step(np.zeros(2))  # still usable


@pytest.mark.parametrize(
    "options,match",
    [
        ({"initial_state": np.zeros(7)}, "initial_state"),
        ({"initial_state": [0, 0, 0, 0, 0, 0, 0, np.nan]}, "initial_state"),
        ({"trajectory": "zigzag"}, "task"),
        ({"trajectory": lambda t: (np.zeros(2), np.zeros(2), np.full(2, np.nan))}, "finite"),
        ({"speed": 1.0}, "options"),
    ],
)
def test_bad_reset_options_leave_state_unchanged(options, match):
    env = SphereRollEnv()
    env.reset(seed=0)
    env.step(np.array([0.5, -0.5]))
    before = env.state
    with pytest.raises(ValueError, match=match):
        env.reset(options=options)
    np.testing.assert_array_equal(env.state, before)


@pytest.mark.parametrize(
    "factory,match",
    [
        (lambda: Step((0.0,)), "target"),
        (lambda: Line((np.nan, 0.0)), "velocity"),
        (lambda: Circle(0.0, 20.0), "radius"),
        (lambda: Circle(1.0, -5.0), "period"),
    ],
)
def test_bad_trajectories(factory, match):
    with pytest.raises(ValueError, match=match):
        factory()


def test_trajectory_derivatives_are_consistent():
    """Velocity and acceleration of each path are the finite differences of its position."""
    for traj in (
        Step((0.2, -0.1)),
        Line((0.1, 0.3), start=(1, 1)),
        Circle(1.2, 17.0, center=(0.5, -0.5), phase=0.3, clockwise=True),
    ):
        for t in (0.0, 1.3, 7.9):
            h = 1e-5
            (p_m, v_m, _), (_p, v, a), (p_p, v_p, _) = traj(t - h), traj(t), traj(t + h)
            np.testing.assert_allclose((p_p - p_m) / (2 * h), v, atol=1e-8)
            np.testing.assert_allclose((v_p - v_m) / (2 * h), a, atol=1e-8)


def test_radius_of_curvature_eq39():
    p = SphereParams()
    assert sphere_env.radius_of_curvature(1.0, 0.5) == pytest.approx(0.072, abs=5e-4)
    e = sphere_env.radius_of_curvature(np.arange(1, 6)[:, None], np.linspace(0.1, 1.5, 7))
    assert e.shape == (5, 7)
    np.testing.assert_allclose(e[2] / e[0], 9.0)  # quadratic in the rolling speed
    # eq. (39) solves the torque balance of eqs. (35), (38) with phi = 0 and Omega = R dtheta / e;
    # the gyroscopic term enters (39) as +Is Omega dtheta (the sign printed just before (39) is
    # the opposite one; (39) and docs/background/model.md agree on this form)
    beta, td = 0.4, 2.0
    ms, mp, r, length, g, i_s = 3.0, 2.0, 0.2, 0.075, 9.81, p.sphere_inertia
    ee = sphere_env.radius_of_curvature(td, beta)
    omega = r * td / ee
    t1 = (
        mp * g * length * math.sin(beta)
        + mp * ee * omega**2 * length * math.cos(beta)
        - r * (ms + mp) * ee * omega**2
    )
    t2 = i_s * omega * td
    assert t1 == pytest.approx(t2, rel=1e-9)
    assert math.isinf(sphere_env.radius_of_curvature(1.0, 0.0))


def test_any_finite_action_keeps_output_in_bounds():
    """Property: whatever finite actions arrive, observations stay in the space, rewards finite."""
    from hypothesis import given, settings
    from hypothesis import strategies as st

    env = SphereRollEnv(model="rolling", task="circle", control_dt=0.15)
    finite = st.floats(-1e6, 1e6, allow_nan=False)

    @settings(max_examples=40, deadline=None)
    @given(
        seed=st.integers(0, 2**31 - 1),
        actions=st.lists(st.tuples(finite, finite), min_size=1, max_size=30),
    )
    def check(seed, actions):
        obs, _ = env.reset(seed=seed)
        assert env.observation_space.contains(obs)
        for action in actions:
            obs, reward, terminated, _, info = env.step(np.array(action))
            assert env.observation_space.contains(obs)
            assert math.isfinite(reward) and not terminated
            assert np.all(np.abs(info["torque"]) <= 2.5)

    check()


@pytest.mark.parametrize("state_index, value", [(4, 2e4), (7, -2e4), (2, 1.2e3 / 0.2)])
def test_a_state_beyond_the_physical_bounds_terminates_like_a_nonfinite_one(state_index, value):
    """Rates above 1e4 rad/s or a robot 1e3 m away: the integration has blown up."""
    env = SphereRollEnv(model="rolling")
    start = np.zeros(8)
    start[state_index] = value
    env.reset(seed=0, options={"initial_state": start})
    _, _, terminated, _, info = env.step(np.zeros(2))
    assert terminated and info["nonfinite"]
    np.testing.assert_array_equal(env.state, start)


def test_physics_dt_is_bounded_where_rk4_stays_accurate():
    """At the largest accepted physics_dt the env's RK4 matches a DOP853 solution (rtol 1e-11)
    of the same zero-order-hold torques over the 20 s paper circle to 5e-5 m; five times larger
    (through ``rk4_step``, as the env refuses it) it is off by more than 1 mm."""
    from scipy.integrate import solve_ivp

    from baselines import LQR, rollout
    from sphere_env.dynamics import accelerations, max_physics_dt
    from sphere_env.trajectories import PAPER_CIRCLE

    with pytest.raises(ValueError, match=r"physics_dt must be in \(0, 0.0201"):
        gym.make("SphereRoll-v1", physics_dt=0.5, control_dt=1.0)
    dt = 0.1
    physics_dt = dt / math.ceil(dt / max_physics_dt())  # the largest accepted step dividing 0.1
    env = gym.make("SphereRoll-v1", task=PAPER_CIRCLE, control_dt=dt, physics_dt=physics_dt)
    torques = rollout(env, LQR(dt), seed=0)["torque"]
    env.reset(seed=0)
    exact = coarse = env.unwrapped.state
    worst_env = worst_coarse = 0.0
    for tau in torques:
        env.step(tau / 2.5)
        exact = solve_ivp(
            lambda t, x, u=tau: np.concatenate([x[4:], accelerations(x, u, model="rolling")]),
            (0.0, dt), exact, method="DOP853", rtol=1e-11, atol=1e-12,
        ).y[:, -1]  # fmt: skip
        coarse = rk4_step(coarse, tau, 5 * physics_dt, 1, model="rolling")
        radius = 0.2
        worst_env = max(
            worst_env, radius * np.abs(env.unwrapped.state[[0, 2]] - exact[[0, 2]]).max()
        )
        worst_coarse = max(worst_coarse, radius * np.abs(coarse[[0, 2]] - exact[[0, 2]]).max())
    assert worst_env < 5e-5
    assert worst_coarse > 1e-3
