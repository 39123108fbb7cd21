"""What the experiment scripts share: a bad config or input ends in one `error:` line."""

from __future__ import annotations

import sys
from collections.abc import Callable, Iterator
from contextlib import contextmanager
from typing import TypeVar

T = TypeVar("T")
# a bad field or value (a CheckpointError is a ValueError), a missing key, a missing or
# unwritable file: what training refuses in one line; anything else keeps its traceback
CONFIG_ERRORS: tuple[type[BaseException], ...] = (ValueError, KeyError, OSError)
# the evaluation scripts also hand `policy.params` to a controller as keyword arguments, where
# an unknown one is a TypeError
USER_ERRORS: tuple[type[BaseException], ...] = (*CONFIG_ERRORS, TypeError)


def error_line(err: BaseException) -> str:
    """The first line of an error's message (a KeyError's without the quotes repr adds)."""
    one = isinstance(err, KeyError) and len(err.args) == 1 and isinstance(err.args[0], str)
    text = err.args[0] if one else str(err)
    return text.splitlines()[0] if text else type(err).__name__


@contextmanager
def exit_on_user_error(errors: tuple[type[BaseException], ...] = USER_ERRORS) -> Iterator[None]:
    """Inside it, one of `errors` prints `error: <its first line>` and exits with status 2
    instead of a traceback."""
    try:
        yield
    except errors as err:
        print(f"error: {error_line(err)}", file=sys.stderr)
        sys.exit(2)


def run_or_exit(fn: Callable[[T], None], cfg: T) -> None:
    """`fn(cfg)` inside `exit_on_user_error()`."""
    with exit_on_user_error():
        fn(cfg)
