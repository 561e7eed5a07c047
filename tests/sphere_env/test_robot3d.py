"""SphereRoll3D-v0 (MuJoCo) against the decoupled models and basic mechanics.

References: SphereRoll-v1 (the corrected decoupled model, integrated by RK4 in numba), the
robot's parameters (masses, inertias), energy conservation (motor work computed independently
from the hinge angles) and the rolling constraint (contact-point velocity).
"""

from __future__ import annotations

import math
import warnings

import gymnasium as gym
import numpy as np
import pytest

mujoco = pytest.importorskip("mujoco")

import sphere_env  # noqa: E402
from sphere_env import Obs, SphereParams  # noqa: E402
from sphere_env.robot3d import SphereRoll3DEnv, build_model, state_to_mujoco  # noqa: E402
from sphere_env.trajectories import Circle, Line, Step  # noqa: E402

HOLD = Step((0.0, 0.0))  # a reference that never moves: the runs below are open loop
V1_INFO_KEYS = {"time", "q", "qd", "position", "reference", "tracking_error", "torque", "nonfinite"}


def _pair(episode_time=5.0, control_dt=0.01, **kwargs):
    env3 = SphereRoll3DEnv(task=HOLD, control_dt=control_dt, episode_time=episode_time, **kwargs)
    env1 = gym.make(
        "SphereRoll-v1", task=HOLD, control_dt=control_dt, episode_time=episode_time, **kwargs
    ).unwrapped
    return env3, env1


def _pendulum_angles(q):
    return np.array([q[1] - q[0], q[3] - q[2]])


def _open_loop(env, actions, initial_state=None):
    """Run ``actions``; return positions, pendulum angles, infos and the motor work (J)."""
    options = {"trajectory": HOLD}
    if initial_state is not None:
        options["initial_state"] = initial_state
    _, info = env.reset(seed=0, options=options)
    positions, angles, infos, work = [], [], [info], 0.0
    for action in actions:
        hinges = env.hinge_angles() if hasattr(env, "hinge_angles") else None
        _, _, terminated, _, info = env.step(action)
        assert not terminated
        if hinges is not None:  # torque is held over the step: work = tau . (hinge change)
            work += float(info["torque"] @ (env.hinge_angles() - hinges))
        positions.append(info["position"])
        angles.append(_pendulum_angles(info["q"]))
        infos.append(info)
    return np.array(positions), np.array(angles), infos, work


def _actions(kind, axis=0, steps=500, dt=0.01):
    t = np.arange(steps) * dt
    a = np.zeros((steps, 2))
    a[:, axis] = 0.12 if kind == "constant" else 0.3 * np.sin(2 * np.pi * 0.5 * t)
    return a


# -- the model --------------------------------------------------------------------------------
@pytest.mark.parametrize(
    "params", [SphereParams(), SphereParams(sphere_mass=1.5, radius=0.3, pendulum_length=0.12)]
)
def test_model_masses_and_inertias_follow_params(params):
    model = build_model(params)
    shell, pend = model.body("shell"), model.body("pendulum")
    assert shell.mass[0] == pytest.approx(params.sphere_mass)
    np.testing.assert_allclose(shell.inertia, params.sphere_inertia, rtol=1e-12)
    np.testing.assert_allclose(shell.ipos, 0.0, atol=1e-15)
    assert pend.mass[0] == pytest.approx(params.pendulum_mass)
    np.testing.assert_allclose(pend.ipos, [0.0, 0.0, -params.pendulum_length], atol=1e-15)
    np.testing.assert_allclose(np.sort(pend.inertia)[1:], params.pendulum_inertia, rtol=1e-12)
    assert model.opt.integrator == mujoco.mjtIntegrator.mjINT_RK4
    assert model.opt.cone == mujoco.mjtCone.mjCONE_ELLIPTIC
    assert model.opt.noslip_iterations == 10
    assert model.opt.gravity[2] == -params.gravity
    # gimbal: hinge alpha about the shell's x axle, beta about the ring's (rotated) y axis
    data = mujoco.MjData(model)
    data.qpos[3] = 1.0
    data.qpos[7] = math.pi / 2
    mujoco.mj_forward(model, data)
    np.testing.assert_allclose(data.xaxis[1], [1, 0, 0], atol=1e-12)
    np.testing.assert_allclose(data.xaxis[2], [0, 0, 1], atol=1e-12)


def test_observation_equals_v1_for_single_axis_states():
    """The same decoupled state gives the same observation in both envs (one axis moving)."""
    rng = np.random.default_rng(3)
    env3, env1 = _pair()
    for axis in (0, 1):
        for _ in range(5):
            q1, rel, dq1, drel = rng.uniform([-3, -1.4, -3, -3], [3, 1.4, 3, 3])
            state = np.zeros(8)
            i, j = (0, 1) if axis == 0 else (2, 3)
            state[[i, j, i + 4, j + 4]] = q1, q1 + rel, dq1, dq1 + drel
            traj = Line((0.1, -0.2), start=(0.05, 0.3))
            obs3, info3 = env3.reset(options={"initial_state": state, "trajectory": traj})
            obs1, info1 = env1.reset(options={"initial_state": state, "trajectory": traj})
            np.testing.assert_allclose(obs3, obs1, atol=2e-6)  # float32 obs, R - contact depth
            np.testing.assert_allclose(info3["q"], info1["q"], atol=1e-5)
            np.testing.assert_allclose(info3["qd"], info1["qd"], atol=1e-9)
            assert set(info3) >= V1_INFO_KEYS
    # the pendulum's angle about the x axle is unrestricted (beyond pi/2 as well)
    state = np.array([0.3, 0.3 + 2.5, 0, 0, 0, 0, 0, 0])
    obs3, _ = env3.reset(options={"initial_state": state})
    assert obs3[Obs.SIN_ALPHA_REL] == pytest.approx(math.sin(2.5), abs=1e-6)
    assert obs3[Obs.COS_ALPHA_REL] == pytest.approx(math.cos(2.5), abs=1e-6)


def test_observation_and_extras_match_mujoco_kinematics():
    """The kernel's angles, rates and extras against MuJoCo's own forward kinematics."""
    env = SphereRoll3DEnv(task=HOLD, episode_time=3.0)
    env.reset(options={"initial_state": [0.2, 0.9, -0.4, -0.1, 1.0, -1.5, 2.0, 0.5]})
    model, scratch = env.mj_model, mujoco.MjData(env.mj_model)
    shell, pend = model.body("shell").id, model.body("pendulum").id
    length = env.params.pendulum_length
    velocity = np.zeros(6)
    rng = np.random.default_rng(0)
    for _ in range(30):
        for _ in range(10):
            obs, _, _, _, info = env.step(rng.uniform(-0.3, 0.3, 2))
        scratch.qpos[:], scratch.qvel[:] = info["qpos"], info["qvel"]
        mujoco.mj_forward(model, scratch)
        axle = scratch.xmat[shell].reshape(3, 3)[:, 0]
        assert info["heading"] == pytest.approx(math.atan2(axle[1], axle[0]), abs=1e-12)
        assert info["axle_tilt"] == pytest.approx(math.asin(axle[2]), abs=1e-12)
        u = (scratch.xipos[pend] - scratch.xpos[shell]) / length
        ang_x, ang_y = math.atan2(u[1], -u[2]), math.atan2(-u[0], math.hypot(u[1], u[2]))
        np.testing.assert_allclose(
            obs[[Obs.SIN_ALPHA_REL, Obs.COS_ALPHA_REL]],
            [math.sin(ang_x), math.cos(ang_x)],
            atol=1e-6,
        )
        np.testing.assert_allclose(
            obs[[Obs.SIN_BETA_REL, Obs.COS_BETA_REL]], [math.sin(ang_y), math.cos(ang_y)], atol=1e-6
        )
        # rates: velocity of the pendulum's centre of mass relative to the sphere's centre
        mujoco.mj_objectVelocity(model, scratch, mujoco.mjtObj.mjOBJ_BODY, pend, velocity, 0)
        omega = velocity[:3]
        du = np.cross(omega, u)
        rate_x = (-u[2] * du[1] + u[1] * du[2]) / (u[1] ** 2 + u[2] ** 2)
        assert obs[Obs.RATE_ALPHA_REL] * Obs.RATE_SCALE == pytest.approx(rate_x, abs=1e-4)
        rot = scratch.xmat[shell].reshape(3, 3)
        assert info["yaw_rate"] == pytest.approx((rot @ info["qvel"][3:6])[2], abs=1e-12)
        np.testing.assert_allclose(obs[Obs.VELOCITY], info["qvel"][:2], atol=1e-6)


# -- straight-line driving against SphereRoll-v1 -------------------------------------------------
@pytest.mark.parametrize("axis", [0, 1])
@pytest.mark.parametrize("kind", ["constant", "sinusoidal"])
def test_straight_driving_matches_v1(kind, axis):
    env3, env1 = _pair()
    actions = _actions(kind, axis)
    pos3, ang3, infos3, work = _open_loop(env3, actions)
    pos1, ang1, infos1, _ = _open_loop(env1, actions)
    travelled = np.abs(pos1[-1]).max()
    assert travelled > 0.5  # a real run: the robot moved
    assert np.abs(pos3 - pos1).max() < 1e-5  # m, over 5 s
    assert np.abs(ang3 - ang1).max() < 1e-4  # rad
    slip = max(info["slip_speed"] for info in infos3)
    assert slip < 1e-5
    if axis == 0:  # driving about the axle: no turn, no tilt
        assert max(abs(info["heading"]) + abs(info["axle_tilt"]) for info in infos3) < 1e-9


def test_paper_model_is_far_off_on_the_same_run():
    """SphereRoll-v0 (printed model) on the same torques: the 3D robot does not follow it."""
    env3 = SphereRoll3DEnv(task=HOLD, episode_time=2.0)
    env0 = gym.make("SphereRoll-v0", task=HOLD, episode_time=2.0).unwrapped
    actions = _actions("constant", steps=200)
    pos3, _, _, _ = _open_loop(env3, actions)
    pos0, _, _, _ = _open_loop(env0, actions)
    assert np.abs(pos3[-1] - pos0[-1]).max() > 0.1  # m; measured: see docs/validation


# -- energy and rolling constraint ----------------------------------------------------------------
def test_energy_balance_and_no_slip_with_both_motors():
    """Motor work = change of total energy (1e-3 relative) over 5 s of 3D driving."""
    env = SphereRoll3DEnv(task=HOLD, episode_time=5.0)
    t = np.arange(500) * 0.01
    actions = np.stack(
        [0.15 * np.sin(2 * np.pi * 0.4 * t) + 0.05, 0.1 * np.cos(2 * np.pi * 0.3 * t)], axis=1
    )
    env.reset(seed=0, options={"trajectory": HOLD})
    energy0 = env.energy()
    _, _, infos, work = _open_loop(env, actions)
    change = env.energy() - energy0
    assert abs(work) > 0.1  # J: the motors did real work
    assert abs(change - work) < 1e-3 * abs(work)
    assert max(info["slip_speed"] for info in infos) < 1e-5
    # independently: MuJoCo's own contact point and the shell's velocity there
    model, scratch = env.mj_model, mujoco.MjData(env.mj_model)
    shell = model.body("shell").id
    velocity = np.zeros(6)
    worst = 0.0
    for info in infos[1::10]:
        scratch.qpos[:], scratch.qvel[:] = info["qpos"], info["qvel"]
        mujoco.mj_forward(model, scratch)
        assert scratch.ncon == 1
        mujoco.mj_objectVelocity(model, scratch, mujoco.mjtObj.mjOBJ_BODY, shell, velocity, 0)
        arm = scratch.contact[0].pos - scratch.xpos[shell]
        point = velocity[3:] + np.cross(velocity[:3], arm)
        worst = max(worst, float(np.hypot(point[0], point[1])))
        assert abs(np.hypot(point[0], point[1]) - info["slip_speed"]) < 1e-7
    assert worst < 1e-5
    assert max(abs(info["axle_tilt"]) for info in infos) > 0.05  # a genuinely 3D run


def test_energy_is_conserved_without_torque():
    env = SphereRoll3DEnv(task=HOLD, episode_time=3.0)
    env.reset(options={"initial_state": [0.0, 0.8, 0.0, -0.5, 2.0, 0.0, 1.0, 0.0]})
    energy0 = env.energy()
    for _ in range(300):
        env.step(np.zeros(2))
    assert abs(env.energy() - energy0) < 1e-5 * abs(energy0)


# -- turning -----------------------------------------------------------------------------------
def _turn(beta, rate=4.0, seconds=6.0, dt=0.005):
    """Roll at ``rate`` rad/s and hold the pendulum tilted sideways by ``beta`` (PD on tau_y).

    Returns the turning radius over the second half (distance / change of direction), the
    mean sideways tilt held, the mean speed and the largest slip speed.
    """
    p = SphereParams()
    mgl = p.pendulum_mass * p.gravity * p.pendulum_length
    env = SphereRoll3DEnv(task=HOLD, control_dt=dt, episode_time=seconds)
    _, info = env.reset(options={"initial_state": [0, 0, 0, 0, rate, rate, 0, 0]})
    vel, side, slip = [], [], 0.0
    for _ in range(round(seconds / dt)):
        tau = mgl * math.sin(beta) + 5.0 * (beta - info["pendulum_tilt"][1])
        tau -= 0.3 * env.mj_data.qvel[7]
        _, _, terminated, _, info = env.step(np.array([0.0, tau / p.max_torque]))
        assert not terminated
        vel.append(info["qvel"][:2])
        side.append(info["pendulum_tilt"][1])
        slip = max(slip, info["slip_speed"])
    vel = np.array(vel[len(vel) // 2 :])
    speed = np.hypot(vel[:, 0], vel[:, 1])
    turned = np.unwrap(np.arctan2(vel[:, 1], vel[:, 0]))
    turned = turned[-1] - turned[0]
    distance = speed.sum() * dt
    radius = distance / turned if turned != 0.0 else math.inf
    return radius, float(np.mean(side[len(side) // 2 :])), float(speed.mean()), slip, turned


def test_turning_with_tilted_pendulum_is_mirror_symmetric():
    """What physics guarantees: a mirrored tilt turns the mirrored way, no tilt no turn.

    The radius against eq. (39) is measured and reported by ``python -m studies.validate``
    (within a few % when beta is the pendulum's tilt from the vertical).
    """
    r_pos, side_pos, speed_pos, slip_pos, turned = _turn(0.3)
    r_neg, side_neg, speed_neg, slip_neg, _ = _turn(-0.3)
    _, _, _, _, turned_zero = _turn(0.0, seconds=2.0)
    assert abs(turned) > 1.0  # rad: it does turn
    assert r_neg == pytest.approx(-r_pos, rel=1e-6)
    assert side_neg == pytest.approx(-side_pos, rel=1e-6)
    assert speed_neg == pytest.approx(speed_pos, rel=1e-9)
    assert abs(turned_zero) < 1e-9
    assert max(slip_pos, slip_neg) < 1e-5
    # the robot turns toward the side the pendulum leans to (a_y > 0: centre of mass toward -x,
    # the left of a robot rolling along +y, so a counter-clockwise turn, radius > 0), the sense
    # eq. (39) gives a positive tilt
    assert np.sign(r_pos) == np.sign(sphere_env.radius_of_curvature(speed_pos / 0.2, side_pos))


# -- Gymnasium API, inputs, failure handling ------------------------------------------------
def test_gym_make_and_checker():
    from gymnasium.utils.env_checker import check_env

    env = gym.make("SphereRoll3D-v0", task="circle")
    assert isinstance(env.unwrapped, SphereRoll3DEnv)
    v1 = gym.make("SphereRoll-v1")
    assert env.action_space == v1.action_space
    assert env.observation_space == v1.observation_space
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        check_env(env.unwrapped, skip_render_check=True)
    sb3_checker = pytest.importorskip("stable_baselines3.common.env_checker")
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        sb3_checker.check_env(env.unwrapped, warn=True)


def test_pickle_round_trip_continues_identically():
    import pickle

    env = SphereRoll3DEnv(task="line")
    env.reset(seed=5)
    for _ in range(10):
        env.step(np.array([0.4, -0.2]))
    clone = pickle.loads(pickle.dumps(env))
    for _ in range(10):
        np.testing.assert_array_equal(
            env.step(np.array([0.1, 0.3]))[0], clone.step(np.array([0.1, 0.3]))[0]
        )


def test_reward_formula_and_saturation():
    env = SphereRoll3DEnv(task=Step((0.3, -0.1)), effort_weight=0.5, error_weight=2.0)
    env.reset(seed=1)
    _, reward, _, _, info = env.step(np.array([3.0, -0.5]))
    np.testing.assert_allclose(info["torque"], [2.5, -1.25])
    expected = -0.01 * (2.0 * info["tracking_error"] + 0.5 * (1.0 + 0.25))
    assert reward == pytest.approx(expected, rel=1e-12)
    assert info["tracking_error"] == pytest.approx(
        np.hypot(*(info["reference"] - info["position"])), rel=1e-12
    )


def test_control_period_is_whole_mujoco_steps():
    env = SphereRoll3DEnv(control_dt=0.05)
    assert env.substeps == 50
    env.reset(seed=0)
    env.step(np.zeros(2))
    assert env.mj_data.time == pytest.approx(0.05, abs=1e-12)


def test_seeded_resets_are_reproducible():
    def run():
        env = SphereRoll3DEnv(task="circle", episode_time=0.5)
        obs, _ = env.reset(seed=42)
        out = [obs]
        for _ in range(20):
            out.append(env.step(np.array([0.2, -0.1]))[0])
        return np.array(out)

    np.testing.assert_array_equal(run(), run())


@pytest.mark.parametrize(
    "kwargs, match",
    [
        ({"control_dt": 0.0105}, "control_dt"),
        ({"physics_dt": -1.0}, "physics_dt"),
        ({"task": "spiral"}, "task"),
        ({"render_mode": "human"}, "render_mode"),
        ({"width": 8}, "width"),
        ({"effort_weight": -1}, "effort_weight"),
        ({"params": {"radius": 0.05}}, "pendulum_length"),
    ],
)
def test_bad_arguments_raise(kwargs, match):
    with pytest.raises(ValueError, match=match):
        SphereRoll3DEnv(**kwargs)


def test_bad_actions_and_options_leave_env_unchanged():
    env = SphereRoll3DEnv()
    env.reset(seed=0)
    env.step(np.array([0.3, 0.1]))
    qpos = env.mj_data.qpos.copy()
    for action in ([np.nan, 0.0], [0.0, np.inf], [1.0, 2.0, 3.0]):
        with pytest.raises(ValueError, match="action"):
            env.step(np.array(action))
    with pytest.raises(ValueError, match="initial_state"):
        env.reset(options={"initial_state": [0.0] * 7})
    with pytest.raises(ValueError, match="options"):
        env.reset(options={"speed": 1})
    np.testing.assert_array_equal(env.mj_data.qpos, qpos)


@pytest.mark.parametrize("torque", [1e9, 1e14])  # huge acceleration; huge control
def test_diverging_simulation_terminates_with_last_finite_state(
    torque, tmp_path, monkeypatch, capfd
):
    monkeypatch.chdir(tmp_path)  # MuJoCo's default handler would write ./MUJOCO_LOG.TXT
    env = SphereRoll3DEnv(disturbance_torque=(torque, -torque))
    env.reset(seed=0)
    qpos = env.mj_data.qpos.copy()
    obs, reward, terminated, _, info = env.step(np.zeros(2))
    assert terminated and info["nonfinite"]
    np.testing.assert_array_equal(env.mj_data.qpos, qpos)
    assert np.all(np.isfinite(obs)) and math.isfinite(reward)
    # The warning went to the logger: nothing on the console, no log file; it is counted.
    assert "WARNING" not in capfd.readouterr().out.upper()
    assert not (tmp_path / "MUJOCO_LOG.TXT").exists()
    assert info["mujoco_warnings"] >= 1
    assert env.reset(seed=0)[1]["mujoco_warnings"] == 0  # counted per episode


def test_custom_callable_trajectory():
    def figure_eight(t):
        return (
            np.array([0.5 * math.sin(t), 0.25 * math.sin(2 * t)]),
            np.array([0.5 * math.cos(t), 0.5 * math.cos(2 * t)]),
            np.array([-0.5 * math.sin(t), -1.0 * math.sin(2 * t)]),
        )

    env = SphereRoll3DEnv(task=figure_eight, episode_time=0.2)
    obs, info = env.reset(seed=0)
    np.testing.assert_allclose(info["position"], [0.0, 0.0], atol=1e-15)
    for _ in range(20):
        obs, _, _, truncated, info = env.step(np.zeros(2))
    assert truncated
    np.testing.assert_allclose(info["reference"], figure_eight(0.2)[0], rtol=1e-12)
    np.testing.assert_allclose(obs[Obs.REF_ACCEL], figure_eight(0.2)[2], rtol=1e-6)


def test_state_conversion_is_rolling_without_slip():
    qpos, qvel = state_to_mujoco([0.4, 0.9, -0.7, -0.2, 1.5, -2.0, 0.8, 0.3])
    np.testing.assert_allclose(qpos[:3], [0.14, 0.08, 0.2])
    rot = np.empty(9)
    mujoco.mju_quat2Mat(rot, qpos[3:7])
    omega = rot.reshape(3, 3) @ qvel[3:6]
    np.testing.assert_allclose(omega, [-1.5, -0.8, 0.0], atol=1e-15)
    contact = qvel[:3] + np.cross(omega, [0.0, 0.0, -0.2])
    np.testing.assert_allclose(contact, 0.0, atol=1e-15)
    for height in (0.0, np.nan, "low"):
        with pytest.raises(ValueError, match="height"):
            state_to_mujoco(np.zeros(8), height=height)


# -- every classical policy runs through the same evaluation loop ----------------------------
def _classical_policies(control_dt):
    """Every policy class the baselines package exports, built for the rolling model."""
    import inspect

    baselines = pytest.importorskip("baselines")
    policies = []
    for name in getattr(baselines, "__all__", []):
        cls = getattr(baselines, name)
        if not (isinstance(cls, type) and hasattr(cls, "predict")):
            continue
        parameters = inspect.signature(cls).parameters
        kwargs = {}
        if "control_dt" in parameters:
            kwargs["control_dt"] = control_dt
        if "model" in parameters:
            kwargs["model"] = "rolling"
        policies.append(cls(**kwargs))
    if not policies:
        pytest.skip("no classical policies in baselines")
    return policies


@pytest.mark.parametrize("task", ["step", "line", Circle(1.0, 20.0, center=(-1.0, 0.0))])
def test_every_classical_policy_runs_on_3d(task):
    baselines = pytest.importorskip("baselines")
    for policy in _classical_policies(control_dt=0.01):
        records = {}
        for env_id in ("SphereRoll3D-v0", "SphereRoll-v1"):
            env = gym.make(env_id, task=task, control_dt=0.01)
            records[env_id] = baselines.rollout(env, policy, seed=7, max_steps=100)
            env.close()
        rec3 = records["SphereRoll3D-v0"]
        assert rec3["observation"].shape == records["SphereRoll-v1"]["observation"].shape
        # the 3D integration keeps up with every controller for the whole second
        assert len(rec3["time"]) == 101 and not rec3["nonfinite"], repr(policy)


def test_rgb_array_rendering():
    env = SphereRoll3DEnv(render_mode="rgb_array", width=160, height=120)
    env.reset(seed=0)
    env.step(np.array([0.5, 0.0]))
    try:
        frame = env.render()
    except RuntimeError as exc:
        assert "MUJOCO_GL" in str(exc)  # the error names what is missing
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    assert frame.shape == (120, 160, 3) and frame.dtype == np.uint8
    assert frame.std() > 1.0  # not a blank image
    env.close()


def test_rendering_without_gl_names_what_is_missing(monkeypatch):
    def no_context(*args, **kwargs):
        raise ImportError("Failed to import OpenGL backend")

    monkeypatch.setattr(mujoco, "Renderer", no_context)
    env = SphereRoll3DEnv(render_mode="rgb_array")
    env.reset(seed=0)
    with pytest.raises(RuntimeError, match="MUJOCO_GL=egl.*MUJOCO_GL=osmesa"):
        env.render()


# -- SphereRoll3D-v1: the heading frame -----------------------------------------------------------
def test_heading_frame_equals_the_ground_frame_while_the_robot_does_not_turn():
    v0 = gym.make("SphereRoll3D-v0", task=HOLD, control_dt=0.01)
    v1 = gym.make("SphereRoll3D-v1", task=HOLD, control_dt=0.01)
    o0, _ = v0.reset(seed=0)
    o1, _ = v1.reset(seed=0)
    np.testing.assert_array_equal(o0, o1)
    for k in range(100):  # straight driving about the x axle: heading stays 0
        action = np.array([0.2 * np.sin(0.1 * k), 0.0])
        o0, *_ = v0.step(action)
        o1, *_, info = v1.step(action)
        np.testing.assert_allclose(o1, o0, atol=1e-9)
    assert abs(info["heading"]) < 1e-9


def test_heading_frame_rates_are_the_derivatives_of_its_angles():
    """The observed tilt rates (current, not differenced) against a central difference of the
    observed tilt angles, while the robot turns (lean and drive together)."""
    env = gym.make("SphereRoll3D-v1", task=HOLD, control_dt=0.001, episode_time=3.0)
    obs, _ = env.reset(seed=0)
    angles, rates, headings = [], [], []
    for k in range(2500):
        action = np.array([0.08 * np.sin(3.0 * k * 0.001), 0.1 * np.sin(2.0 * k * 0.001)])
        obs, *_, info = env.step(action)
        angles.append([np.arctan2(obs[8], obs[9]), np.arctan2(obs[10], obs[11])])
        rates.append(10.0 * obs[12:14])
        headings.append(info["heading"])
    angles, rates = np.unwrap(np.array(angles), axis=0), np.array(rates)
    assert np.ptp(headings) > 0.05  # it did turn
    assert np.abs(rates).max() < 90.0  # unclipped
    diff = (angles[2:] - angles[:-2]) / 0.002
    scale = np.abs(rates).max()
    np.testing.assert_allclose(diff, rates[1:-1], atol=0.02 * scale)


# -- SphereRoll3D-v2: v1 with the axle tilt observed ----------------------------------------------
def test_v2_is_v1_with_the_axle_tilt_from_mujocos_frame_appended():
    """Entries 0-13 are v1's on the same actions; entry 14 is the tilt of the shell's axle (its
    x axis in MuJoCo's body frame) above the horizontal, while the robot turns."""
    v1 = gym.make("SphereRoll3D-v1", task=HOLD, control_dt=0.01)
    v2 = gym.make("SphereRoll3D-v2", task=HOLD, control_dt=0.01)
    assert v2.observation_space.shape == (15,)
    o1, _ = v1.reset(seed=0)
    o2, _ = v2.reset(seed=0)
    shell = v2.unwrapped.mj_model.body("shell").id
    tilts = []
    for k in range(300):
        action = np.array([0.15 * np.sin(0.02 * k), 0.2 * np.sin(0.03 * k)])
        o1, *_ = v1.step(action)
        o2, *_ = v2.step(action)
        np.testing.assert_array_equal(o2[:14], o1)
        axle = v2.unwrapped.mj_data.xmat[shell].reshape(3, 3)[:, 0]
        assert o2[14] == pytest.approx(math.asin(axle[2]), abs=1e-6)
        tilts.append(o2[14])
    assert np.ptp(tilts) > 0.1  # the axle did tilt


def test_v2_tilt_sign_follows_sideways_rolling():
    """Rolling sideways by s tilts the axle by -s / R (the lean axis of the decoupled model)."""
    env = gym.make("SphereRoll3D-v2", task=HOLD, control_dt=0.01)
    obs, info = env.reset(seed=0)
    start = info["position"][0]
    for _ in range(60):
        obs, *_, info = env.step(np.array([0.0, 0.3]))
    radius = env.unwrapped.params.radius
    shift = info["position"][0] - start
    assert abs(shift) > 0.01
    assert obs[14] == pytest.approx(-shift / radius, rel=0.05)


def test_observe_tilt_must_be_a_bool():
    with pytest.raises(ValueError, match="observe_tilt"):
        SphereRoll3DEnv(observe_tilt="yes")


def test_the_v1_lqr_tracks_the_paper_circle_on_the_3d_robot_in_the_heading_frame():
    from baselines import LQR, rollout
    from sphere_env.trajectories import PAPER_CIRCLE

    def rms(env_id):
        env = gym.make(env_id, task=PAPER_CIRCLE, control_dt=0.1)
        rec = rollout(env, LQR(0.1), seed=0)
        return np.sqrt(np.mean(np.sum((rec["position"] - rec["reference"]) ** 2, axis=1)))

    on_v1, on_3d = rms("SphereRoll-v1"), rms("SphereRoll3D-v1")
    assert on_3d == pytest.approx(on_v1, rel=0.05)  # measured 16.06 against 16.04 mm
    assert rms("SphereRoll3D-v0") > 1.0  # the ground-frame observation loses it (metres)


def test_rgb_array_frames_draw_the_reference_path_and_the_trail():
    from baselines import LQR
    from sphere_env.trajectories import PAPER_CIRCLE

    env = gym.make("SphereRoll3D-v1", task=PAPER_CIRCLE, control_dt=0.1, render_mode="rgb_array")
    obs, _ = env.reset(seed=0)
    try:
        env.render()
    except RuntimeError as exc:
        pytest.skip(f"no offscreen OpenGL here: {exc}")
    base = env.unwrapped
    before = base._renderer.scene.ngeom  # the model's geoms and the path, no trail yet
    policy = LQR(0.1)
    for _ in range(30):
        obs, *_ = env.step(policy.predict(obs)[0])
    frame = env.render()
    assert base._renderer.scene.ngeom - before == 30  # one trail segment per step
    orange = (
        (frame[..., 0] > 200) & (frame[..., 1] > 100) & (frame[..., 1] < 170) & (frame[..., 2] < 70)
    )
    assert orange.sum() > 100  # the path ahead is drawn
    env.close()


def test_the_benchmark_rows_count_mujoco_warnings():
    from baselines import LQR
    from studies.common.episodes import episode_metrics, run_single

    calm, wild = (
        run_single("SphereRoll3D-v1", 0.1, "step", [0], LQR(0.1), kwargs)[0]
        for kwargs in (
            {"episode_time": 1.0},
            {"episode_time": 1.0, "disturbance_torque": (1e9, -1e9)},
        )
    )
    assert episode_metrics(calm, "step")["mujoco_warnings"] == 0
    row = episode_metrics(wild, "step")
    assert row["mujoco_warnings"] >= 1 and row["failed"]
