"""Domain randomization: each reset draws the plant from the env's generator, recorded in info."""

import gymnasium as gym
import numpy as np
import pytest

import sphere_env  # noqa: F401

RANDOM = {"sphere_mass": 0.2, "pendulum_mass": 0.2, "pendulum_length": 0.1}


def _actions(n, seed=0):
    return np.random.default_rng(seed).uniform(-0.3, 0.3, size=(n, 2))


def test_the_drawn_plant_is_the_plant_stepped():
    """An env with randomization moves exactly like an env built with the drawn parameters."""
    env = gym.make("SphereRoll-v1", task="circle", control_dt=0.1, randomize=RANDOM)
    _, info = env.reset(seed=5)
    drawn = {name: info[f"param_{name}"] for name in RANDOM}
    nominal = sphere_env.SphereParams()
    for name, r in RANDOM.items():
        assert abs(drawn[name] / getattr(nominal, name) - 1.0) <= r
    same = gym.make("SphereRoll-v1", task="circle", control_dt=0.1, params=drawn)
    same.reset(seed=5)
    for action in _actions(50):
        a = env.step(action)[4]
        b = same.step(action)[4]
        np.testing.assert_array_equal(a["position"], b["position"])
        assert a["param_sphere_mass"] == drawn["sphere_mass"]  # fixed over the episode


def test_each_reset_draws_anew_and_the_vector_env_agrees_bit_for_bit():
    single = gym.make("SphereRoll-v0", task="step", control_dt=0.15, randomize=RANDOM)
    venv = gym.make_vec("SphereRoll-v0", num_envs=3, task="step", control_dt=0.15,
                        randomize=RANDOM)  # fmt: skip
    _, vinfo = venv.reset(seed=[7, 8, 9])
    draws = []
    for i, seed in enumerate((7, 8, 9)):
        _, info = single.reset(seed=seed)
        draws.append(info["param_pendulum_mass"])
        assert info["param_pendulum_mass"] == vinfo["param_pendulum_mass"][i]
    assert len(set(draws)) == 3
    _, info = single.reset(seed=7)
    positions = []
    for action in _actions(30, 1):
        positions.append(single.step(action)[4]["position"])
    venv.reset(seed=[7, 8, 9])
    for k, action in enumerate(_actions(30, 1)):
        vinfo = venv.step(np.tile(action, (3, 1)))[4]
        np.testing.assert_array_equal(vinfo["position"][0], positions[k])


def test_no_spread_is_the_nominal_plant_and_the_task_draw_is_unchanged():
    plain = gym.make("SphereRoll-v1", task="line", control_dt=0.1)
    zero = gym.make("SphereRoll-v1", task="line", control_dt=0.1, randomize={"sphere_mass": 0.0})
    _, a = plain.reset(seed=2)
    _, b = zero.reset(seed=2)
    np.testing.assert_array_equal(a["reference"], b["reference"])
    for action in _actions(20, 2):
        np.testing.assert_array_equal(plain.step(action)[4]["position"],
                                      zero.step(action)[4]["position"])  # fmt: skip
    assert "param_sphere_mass" not in a and b["param_sphere_mass"] == 3.0


@pytest.mark.parametrize(
    "randomize, message",
    [
        ({"radius": 0.1}, "randomize keys must be drawn from"),
        ({"sphere_mass": 0.7}, r"must be in \[0, 0.5\]"),
        ([0.2], "randomize must be a dict"),
    ],
)
def test_bad_randomize(randomize, message):
    with pytest.raises(ValueError, match=message):
        gym.make("SphereRoll-v1", randomize=randomize)


def test_the_3d_robot_refuses_randomization():
    pytest.importorskip("mujoco")
    with pytest.raises(ValueError, match="randomize must be None for SphereRoll3D"):
        gym.make("SphereRoll3D-v0", randomize=RANDOM)
