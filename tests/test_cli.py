import pytest

from giveway.cli import CONFIG_ERRORS, error_line, exit_on_user_error, run_or_exit
from giveway.training.checkpoint import CheckpointError


def test_a_user_error_exits_with_status_2_and_its_first_line(capsys):
    with pytest.raises(SystemExit) as stop, exit_on_user_error():
        raise ValueError("env.gap_width=-1: must be > 0\n  (details)")
    assert stop.value.code == 2
    assert capsys.readouterr().err == "error: env.gap_width=-1: must be > 0\n"


def test_a_key_error_loses_the_quotes_of_its_repr():
    assert error_line(KeyError("unknown policy 'x'")) == "unknown policy 'x'"
    assert error_line(FileNotFoundError()) == "FileNotFoundError"


def test_each_user_error_kind_is_one_line(capsys):
    for err in (KeyError("k"), OSError("disk"), CheckpointError("old"), TypeError("params")):

        def fail(_cfg, err=err):
            raise err

        with pytest.raises(SystemExit):
            run_or_exit(fail, None)
        assert capsys.readouterr().err.startswith("error: ")


def test_training_keeps_the_traceback_of_a_type_error():
    # training takes no controller params, so a TypeError there is a bug, not a bad input
    with pytest.raises(TypeError), exit_on_user_error(CONFIG_ERRORS):
        raise TypeError("unsupported operand")
