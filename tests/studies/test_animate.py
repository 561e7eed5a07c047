"""studies.animate: the paper-circle GIF (top view beside the 3D view)."""

import pytest

pytest.importorskip("mujoco")
pytest.importorskip("pygame")
PIL = pytest.importorskip("PIL.Image")

from studies import animate  # noqa: E402


def test_writes_a_gif_of_the_episode(tmp_path):
    try:
        code = animate.main(
            ["--out", str(tmp_path), "--episode-time", "0.8", "--every", "2", "--scale", "0.25"]
        )
    except SystemExit as exc:  # no offscreen OpenGL on this machine
        pytest.skip(f"no offscreen OpenGL here ({exc})")
    assert code == 0
    gif = PIL.open(tmp_path / "paper_circle_3d.gif")
    assert gif.n_frames == 5  # steps 0, 2, 4, 6 and the last (8) of 0.8 s at 0.1 s
    assert gif.size == (round(0.25 * (500 + 666)), 125)


def test_bad_arguments(tmp_path):
    with pytest.raises(SystemExit):
        animate.main(["--out", str(tmp_path), "--every", "0"])
    with pytest.raises(SystemExit):
        animate.main(["--out", str(tmp_path), "--scale", "3"])
