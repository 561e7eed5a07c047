"""The distillation command line (bad input: a one-line error that writes nothing), its teacher."""

import numpy as np
import pytest


@pytest.mark.parametrize(
    "extra, message",
    [
        (["--rounds", "0"], "rounds must be"),
        (["--control-dt", "-1"], "control_dt"),
        (["--near-path", "0.05"], "near_path needs init_from"),
        (["--init-from", "missing.pt"], "init_from must be a shipped-format agent"),
        (["--init-from", "missing.pt", "--near-path", "-1"], "near_path must be in (0, inf)"),
    ],
)
def test_distill_cli_bad_arguments_are_one_line_errors(tmp_path, capsys, extra, message):
    from studies.distill3d.cli import main

    out = tmp_path / "run"
    with pytest.raises(SystemExit) as exc:
        main(["--out", str(out), *extra])
    assert exc.value.code == 2
    err = capsys.readouterr().err
    assert message in err and "Traceback" not in err
    assert err.strip().splitlines()[-1].startswith("python -m studies.distill3d: error:")
    assert not out.exists()


def test_near_path_teacher_takes_the_follower_only_near_a_moving_reference():
    from agents import load_pretrained
    from baselines import LQR
    from baselines.follower3d import MOVING_SPEED
    from studies.distill3d.teacher import NearPathTeacher

    # two policies whose actions differ: the decoupled LQR on v1's 14 entries, and the
    # shipped memoryless SphereRoll3D-v2 agent on all 15
    follower = LQR(0.1)
    agent = load_pretrained("ppo", env_id="SphereRoll3D-v2", control_dt=0.1)
    teacher = NearPathTeacher(follower, agent, 0.05, lambda obs: obs[:, :14])
    rng = np.random.default_rng(0)
    obs = rng.normal(scale=0.05, size=(256, 15)).astype(np.float32)
    obs[:128, 2:4] = -obs[:128, 6:8]  # half the references at rest: velocity error = -velocity
    labels, state = teacher.predict(obs, None, np.ones(256, dtype=bool))
    speed = np.hypot(*(obs[:, 2:4] + obs[:, 6:8]).T)
    near = (speed > MOVING_SPEED) & (np.hypot(obs[:, 0], obs[:, 1]) < 0.05)
    assert 20 < near.sum() < 200 and not near[:128].any()
    np.testing.assert_allclose(labels[near], follower.predict(obs[near, :14])[0], atol=1e-6)
    np.testing.assert_allclose(labels[~near], agent.predict(obs[~near])[0], atol=1e-6)
    assert np.abs(labels[near] - agent.predict(obs[near])[0]).max() > 1e-3
    with pytest.raises(ValueError, match=r"radius must be in \(0, inf\)"):
        NearPathTeacher(follower, agent, 0.0, lambda obs: obs)
