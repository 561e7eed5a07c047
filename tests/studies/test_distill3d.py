"""The distillation command line: bad input is a one-line error that writes nothing."""

import pytest


@pytest.mark.parametrize(
    "extra, message",
    [(["--rounds", "0"], "rounds must be"), (["--control-dt", "-1"], "control_dt")],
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
