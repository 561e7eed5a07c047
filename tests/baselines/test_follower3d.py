"""PathFollower3D on the full 3D robot (MuJoCo), and the car model it rests on."""

import gymnasium as gym
import numpy as np
import pytest

import sphere_env  # noqa: F401
from baselines import LQR, PathFollower3D
from sphere_env.trajectories import PAPER_CIRCLE, Circle, Line

pytest.importorskip("mujoco")


def _steady_turn(dt, lean_reference, episode_time):
    """The LQR rolls at 0.2 m/s, and from 3 s on holds that speed while a sideways reference
    acceleration leans its pendulum, so the axle tilts and the robot turns. Returns MuJoCo's
    heading, axle tilt and centre speed, and the observed lean pendulum angle, per step."""
    env = gym.make(
        "SphereRoll3D-v1", task=Line((0.0, 0.2)), control_dt=dt, episode_time=episode_time
    )
    lqr = LQR(dt)
    obs, info = env.reset(seed=0)
    rows = []
    for k in range(env.unwrapped.max_steps):
        o = obs.copy()
        if k * dt >= 3.0:
            o[0], o[1], o[2], o[3], o[4], o[5] = 0.0, 0.0, -o[6], 0.2 - o[7], lean_reference, 0.0
        obs, *_, info = env.step(lqr.predict(o)[0])
        rows.append(
            (
                info["heading"],
                info["axle_tilt"],
                np.hypot(*(info["qvel"][:2])),
                np.arctan2(obs[10], obs[11]),
            )
        )
    heading, tilt, speed, lean = np.array(rows).T
    return {"heading": heading, "tilt": tilt, "speed": speed, "lean": lean}


def test_heading_turns_at_v_tan_tilt_over_r():
    """The premise: rolling forward at v on an axle tilted by phi turns the heading at
    v tan(phi) / R, read off MuJoCo's state (heading, axle tilt, centre velocity)."""
    dt = 0.05
    turn = _steady_turn(dt, 0.1, episode_time=8.0)
    rate = np.gradient(np.unwrap(turn["heading"]), dt)
    predicted = turn["speed"] * np.tan(turn["tilt"]) / 0.2
    late = slice(int(5.0 / dt), None)  # a steady turn with the axle tilted by 15-25 deg
    assert np.min(np.abs(predicted[late])) > 0.2  # it does turn
    np.testing.assert_allclose(rate[late], predicted[late], rtol=0.05)


def test_a_steady_turn_leans_the_pendulum_for_its_centripetal_acceleration():
    """The car model's acceleration bound counts a turn's centripetal part: in MuJoCo the lean
    pendulum of a robot in a steady turn hangs where the decoupled lean axis holds it for the
    same sideways acceleration (``- v dh/dt`` along the axle), as the paper's eq. (39) says."""
    dt, radius = 0.05, 0.2
    model = LQR(dt).axis_model
    angle_per_accel, _ = model.steady_acceleration()
    for lean_reference in (0.05, 0.15):  # tilts of about 11 and 32 deg
        turn = _steady_turn(dt, lean_reference, episode_time=10.0)
        late = slice(int(6.0 / dt), -1)
        turn_rate = np.gradient(np.unwrap(turn["heading"]), dt)[late]
        sideways = -turn["speed"][late] * turn_rate
        predicted = angle_per_accel * sideways / (model.ground_sign[1] * radius)
        assert np.abs(np.mean(sideways)) > 0.03  # m/s^2: a real turn
        np.testing.assert_allclose(np.mean(turn["lean"][late]), np.mean(predicted), rtol=0.1)


def _episodes(task, control_dt, seeds, policy=None, **kw):
    venv = gym.make_vec(
        "SphereRoll3D-v1", num_envs=len(seeds), task=task, control_dt=control_dt, **kw
    )
    policy = PathFollower3D(control_dt) if policy is None else policy
    obs, info = venv.reset(seed=list(seeds))
    n = len(seeds)
    state, start = None, np.ones(n, dtype=bool)
    err, tilt, slip, est, position = [], [], [], [], []
    while True:
        action, state = policy.predict(obs, state, start)
        start[:] = False
        obs, _, term, trunc, info = venv.step(action)
        err.append(info["tracking_error"])
        tilt.append(np.abs(info["axle_tilt"]))
        slip.append(info["slip_speed"])
        est.append(state[:, 0] - info["axle_tilt"])
        position.append(info["position"])
        if np.any(term | trunc):
            break
    return {
        "final": err[-1],
        "max_error": np.max(err, axis=0),
        "rms": np.sqrt(np.mean(np.square(err), axis=0)),
        "tilt": np.max(tilt, axis=0),
        "tilt_per_step": np.array(tilt),
        "error_per_step": np.array(err),
        "position_per_step": np.array(position),
        "slip": np.max(slip, axis=0),
        "estimate_error": np.max(np.abs(est), axis=0),
        "terminated": term,
        "warnings": info["mujoco_warnings"],
    }


@pytest.mark.parametrize("control_dt", [0.1, 0.15])
def test_random_steps_in_every_direction(control_dt):
    """Steps of 0.1-0.5 m in any direction from rest (sideways ones too): within 5 cm at the
    end, the axle under 60 deg, no slip, MuJoCo stable; the tilt estimate follows MuJoCo's."""
    out = _episodes("step", control_dt, range(10))
    assert np.all(out["final"] < 0.05), out["final"]
    assert np.all(np.degrees(out["tilt"]) < 60.0)
    assert np.all(out["slip"] < 1e-3)
    assert not out["terminated"].any() and np.all(out["warnings"] == 0)
    assert np.all(np.degrees(out["estimate_error"]) < 8.0)  # integrated at the control period


def test_no_runaway_on_the_larger_shell_at_the_longest_period():
    """The 0.25 m shell at 0.15 s on the random circle that starts 72 deg off the rolling
    direction (it once ran away with the axle at 68 deg): the tilt stays within 5 deg of
    max_tilt and the robot within 1 m of the reference."""
    params = {"radius": 0.25}
    out = _episodes("circle", 0.15, [3], policy=PathFollower3D(0.15, params=params), params=params)
    assert np.degrees(out["tilt"][0]) < 40.0 + 5.0
    assert out["max_error"][0] < 1.0


@pytest.mark.parametrize("control_dt", [0.1, 0.15])
@pytest.mark.parametrize(
    "task, seeds",
    [("line", [1, 4, 8]), ("circle", [0, 4, 9])],
    ids=["lines along the axle", "fast circles"],
)
def test_tilt_stays_near_max_tilt_and_the_robot_stays_near_the_path(task, control_dt, seeds):
    """Random lines that start moving along the axle, and fast circles: MuJoCo's axle tilt
    stays within 5 deg of max_tilt, the shell does not slip, and the robot never falls
    more than 1 m behind (no runaway); it ends within 5 cm."""
    out = _episodes(task, control_dt, seeds)
    assert np.all(np.degrees(out["tilt"]) < 40.0 + 5.0), np.degrees(out["tilt"])
    assert np.all(out["slip"] < 1e-3), out["slip"]
    assert np.all(out["max_error"] < 1.0), out["max_error"]
    assert np.all(out["final"] < 0.05), out["final"]
    assert not out["terminated"].any() and np.all(out["warnings"] == 0)


def test_a_fast_robot_turns_wider_instead_of_braking_on_a_tilted_axle():
    """Random circles 177 and 198 at 0.15 s (seeds outside the test set): the robot catches
    up fast with the axle tilted, and braking there to the turn's speed once swung the drive
    pendulum over (the axle at 77-83 deg). Bounding the pursuit's tilt by the
    robot's speed keeps the axle within 5 deg of max_tilt and the robot within 1 m."""
    out = _episodes("circle", 0.15, [177, 198])
    assert np.all(np.degrees(out["tilt"]) < 40.0 + 5.0), np.degrees(out["tilt"])
    assert np.all(out["max_error"] < 1.0), out["max_error"]
    without = PathFollower3D(0.15)
    without.fast_turn_factor = np.inf  # the bound off: the runaway comes back
    before = _episodes("circle", 0.15, [177, 198], policy=without)
    assert np.all(np.degrees(before["tilt"]) > 60.0), np.degrees(before["tilt"])


@pytest.mark.parametrize(("control_dt", "seed"), [(0.1, 144), (0.15, 163)])
def test_a_damped_pursuit_tilt_stops_at_its_target(control_dt, seed):
    """Random circles outside the test set, the paper's robot: with the pursuit's lean LQR
    damped on the tilt rate the axle stays within 5 deg of max_tilt and the robot within
    1 m; the follower as it was before the damping (the weight on the rate 1 instead of 3,
    the tilt rate 0.5 rad/s at every speed) overshoots its target tilt, the axle passes
    60 deg and the robot runs away."""
    out = _episodes("circle", control_dt, [seed])
    assert np.degrees(out["tilt"][0]) < 40.0 + 5.0, np.degrees(out["tilt"])
    assert out["max_error"][0] < 1.0, out["max_error"]
    former = PathFollower3D(control_dt)
    former.tilt_lqr = LQR(control_dt, state_weights=(30.0, 0.0, 1.0, 0.1))
    former.slow_tilt_rate = former.max_tilt_rate
    before = _episodes("circle", control_dt, [seed], policy=former)
    assert np.degrees(before["tilt"][0]) > 60.0, np.degrees(before["tilt"])
    assert before["max_error"][0] > 1.0, before["max_error"]


@pytest.mark.parametrize("control_dt", [0.1, 0.15])
def test_a_circle_faster_than_max_speed_that_starts_along_the_axle(control_dt):
    """A 0.44 m/s circle (above ``max_speed``) whose reference first runs 80 deg off the
    rolling direction: the robot falls behind while it turns, then catches up without
    overspeeding into a runaway (it once ended 15 m away with the axle at 85 deg)."""
    radius, phase = 1.4, np.radians(80.0)
    center = (-radius * np.cos(phase), -radius * np.sin(phase))
    circle = Circle(radius, 20.0, center=center, phase=phase)
    out = _episodes(circle, control_dt, [0])
    assert np.degrees(out["tilt"][0]) < 40.0 + 5.0
    assert out["max_error"][0] < 1.0
    assert out["final"][0] < 0.05
    assert out["slip"][0] < 1e-3


def test_a_robot_at_rest_tilts_faster_to_roll_with_a_reference_along_its_axle():
    """From rest, a reference running along the axle at 0.15 m/s: while the robot rolls slower
    than ``slow_speed`` the pursuit tilts the axle at up to ``slow_tilt_rate`` (0.75 rad/s at
    0.1 s, the former 0.5 above that speed), so MuJoCo's axle passes 30 deg sooner than under
    the former rate, the robot rolls sideways with the reference and stays closer to it, and
    the axle stays within 5 deg of max_tilt (the back-up start, which this slow reference
    would trigger, off). At 0.15 s the rate stays 0.5 rad/s: the same
    torques as before."""
    line = Line((0.15, 0.0))
    policy = PathFollower3D(0.1)
    assert policy.slow_tilt_rate == pytest.approx(0.75)
    former = PathFollower3D(0.1)
    former.slow_tilt_rate = former.max_tilt_rate
    for p in (policy, former):  # the pursuit from rest, without the back-up start
        p.backup_ref_speed = 0.0
    out, out_0 = (_episodes(line, 0.1, [0], policy=p, episode_time=6.0) for p in (policy, former))
    # time (s) at the end of the first step past 30 deg
    at_30 = [
        (np.argmax(np.degrees(o["tilt_per_step"][:, 0]) > 30.0) + 1) * 0.1 for o in (out, out_0)
    ]
    assert at_30[0] <= at_30[1] - 0.15, at_30  # s
    assert out["rms"][0] < 0.97 * out_0["rms"][0]
    assert np.degrees(out["tilt"][0]) < 40.0 + 5.0
    slow = PathFollower3D(0.15)
    assert slow.slow_tilt_rate == slow.max_tilt_rate  # the 0.15 s law is the former one
    obs = np.random.default_rng(0).normal(0.0, 0.2, (64, 14))
    unchanged = PathFollower3D(0.15)
    unchanged.slow_speed = 0.0  # never slow: max_tilt_rate everywhere
    np.testing.assert_array_equal(slow.predict(obs)[0], unchanged.predict(obs)[0])


def test_a_slow_reference_along_the_axle_is_joined_by_backing_up_first():
    """From rest, a reference running along the axle (ground +x) at 0.1 m/s. One arc of the
    tightest pursuit turn (radius ``r = R / tan 30 deg``, 0.35 m) ends about ``r`` beside the
    path, as the follower without the back-up start shows; rolling back first by about ``r``
    (the car model's distance for a path at 90 deg: ``r tan 45 deg``) lets the turn end on
    the path, so the error after 3 s falls well below the single arc's. A reference at
    0.25 m/s, faster than ``backup_ref_speed``, is turned onto without backing up; at 0.15 s
    the follower never backs up."""
    control_dt = 0.1
    policy, single_arc = PathFollower3D(control_dt), PathFollower3D(control_dt)
    single_arc.backup_ref_speed = 0.0  # never backs up
    r = policy.radius / np.tan(policy.max_tilt - policy.tilt_margin)
    slow = Line((0.1, 0.0))
    out, out_1 = (_episodes(slow, control_dt, [0], policy=p) for p in (policy, single_arc))
    rolled = [o["position_per_step"][:, 0, 1] for o in (out, out_1)]  # along ground y
    assert -1.5 * r < rolled[0].min() < -0.8 * (r - policy.backup_lead), rolled[0].min()
    assert rolled[1].min() > -0.01 and rolled[1].max() > 0.8 * r  # the single arc's offset
    late = int(3.0 / control_dt)
    rms = [np.sqrt(np.mean(o["error_per_step"][late:, 0] ** 2)) for o in (out, out_1)]
    assert rms[0] < 0.5 * rms[1], rms
    assert np.degrees(out["tilt"][0]) < 40.0 + 5.0
    assert out["final"][0] < 0.05 and out["slip"][0] < 1e-3
    fast = _episodes(Line((0.25, 0.0)), control_dt, [0], policy=PathFollower3D(control_dt))
    assert fast["position_per_step"][:, 0, 1].min() > -0.05
    assert PathFollower3D(0.15).backup_ref_speed == 0.0  # not at 0.15 s: no reference slower


def test_a_circle_is_backed_up_for_at_a_speed_a_line_is_not():
    """From rest, a 0.2 m/s reference along the axle: on a line (faster than
    ``backup_ref_speed``) the robot turns onto it without rolling back; on a circle of
    0.6 m radius that starts the same way (slower than ``circle_ref_speed``, as it curves
    back toward the robot) it rolls back first, by about the car model's distance, with the
    axle within 5 deg of max_tilt, and ends on the circle."""
    control_dt = 0.1
    policy = PathFollower3D(control_dt)
    assert policy.backup_ref_speed < 0.2 < policy.circle_ref_speed
    r = policy.radius / np.tan(policy.max_tilt - policy.tilt_margin)
    radius, speed = 0.6, 0.2
    circle = Circle(radius, 2.0 * np.pi * radius / speed, center=(0.0, radius), phase=-np.pi / 2)
    line, curved = (
        _episodes(task, control_dt, [0], policy=PathFollower3D(control_dt), episode_time=10.0)
        for task in (Line((speed, 0.0)), circle)
    )
    assert line["position_per_step"][:, 0, 1].min() > -0.05
    rolled = curved["position_per_step"][:, 0, 1].min()
    assert -1.5 * r < rolled < -0.8 * (r - policy.backup_lead), rolled
    assert np.degrees(curved["tilt"][0]) < 40.0 + 5.0
    assert curved["final"][0] < 0.05 and curved["slip"][0] < 1e-3


def test_a_reference_that_stops_starts_a_fresh_fixed_target_law():
    """State slot 2 holds the back-up start's phase on a moving reference and the "rolling
    away" flag on a fixed one: a reference that has just stopped is pursued as a fixed
    target with no rolling away carried over. The target (0.3, 0.3) m lies where that flag's
    hysteresis decides (its pursuit circle 1.25 times the smallest turning circle)."""
    env = gym.make("SphereRoll3D-v1", task="step", control_dt=0.1)
    obs, _ = env.reset(seed=0)
    obs = obs[None].copy()
    obs[0, :8] = [0.3, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0]  # a fixed target, the robot at rest
    policy = PathFollower3D(0.1)
    fresh, _ = policy.predict(obs, np.zeros((1, 5)))
    after_path, _ = policy.predict(obs, np.array([[0.0, 0.0, 2.0, 1.0, 1.0]]))
    rolling_away, _ = policy.predict(obs, np.array([[0.0, 0.0, 1.0, 0.0, 0.0]]))
    np.testing.assert_array_equal(after_path, fresh)
    assert not np.allclose(rolling_away, fresh)  # the flag itself still counts


def test_a_reference_that_starts_moving_starts_without_a_carried_phase():
    """The mirror of the test above: a reference that starts moving after a fixed target's
    step with the rolling-away flag set is not read as a back-up start under way. A 0.3 m/s
    reference along the axle is faster than the back-up start's limits, so a fresh state
    pursues it at once, while a back-up phase carried over would roll the robot back."""
    env = gym.make("SphereRoll3D-v1", task="step", control_dt=0.1)
    obs, _ = env.reset(seed=0)
    obs = obs[None].copy()
    obs[0, :8] = [0.0, 0.0, 0.3, 0.0, 0.0, 0.0, 0.0, 0.0]  # moving along the axle, at rest
    policy = PathFollower3D(0.1)
    fresh, _ = policy.predict(obs, np.zeros((1, 5)))
    after_target, _ = policy.predict(obs, np.array([[0.0, 0.0, 1.0, 0.0, 0.0]]))
    backing_up, _ = policy.predict(obs, np.array([[0.0, 0.0, 1.0, 1.0, 1.0]]))
    np.testing.assert_array_equal(after_target, fresh)
    assert backing_up[0, 0] < 0.0 < fresh[0, 0]  # the phase itself still counts


def test_a_smaller_max_tilt_is_kept_too():
    """max_tilt=25 deg on a fast line along the axle: the axle stays within 5 deg of it."""
    policy = PathFollower3D(0.1, max_tilt=np.radians(25.0))
    out = _episodes(Line((0.25, 0.0)), 0.1, [0], policy=policy)
    assert np.degrees(out["tilt"][0]) < 25.0 + 5.0
    assert out["slip"][0] < 1e-3 and out["max_error"][0] < 1.0


def test_paper_circle_within_2_cm():
    out = _episodes(PAPER_CIRCLE, 0.1, [0])
    assert out["rms"][0] < 0.02
    assert out["slip"][0] < 1e-3


def test_state_protocol_and_bad_input():
    policy = PathFollower3D(0.1)
    obs = np.zeros((3, 14), dtype=np.float32)
    obs[:, [9, 11]] = 1.0  # pendulums hanging
    obs[:, 6] = 0.1  # rolling sideways: the tilt estimate moves
    action, state = policy.predict(obs)
    assert action.shape == (3, 2) and state.shape == (3, 5)
    _, later = policy.predict(obs, state, np.array([False, True, False]))
    assert later[1, 0] == pytest.approx(state[1, 0])  # restarted: one step from zero again
    assert later[0, 0] == pytest.approx(3 * state[0, 0])  # trapezoid, at rest before the start
    single, single_state = policy.predict(obs[0])
    assert single.shape == (2,) and single_state.shape == (1, 5)
    with pytest.raises(ValueError, match="state must have shape"):
        policy.predict(obs, np.zeros((2, 5)))
    with pytest.raises(ValueError, match="max_tilt"):
        PathFollower3D(0.1, max_tilt=2.0)
