"""What the experiment scripts share: a bad config or input ends in one `error:` line."""

from __future__ import annotations

import sys
from collections.abc import Callable
from typing import TypeVar

from giveway.training.checkpoint import CheckpointError

T = TypeVar("T")
USER_ERRORS = (ValueError, KeyError, TypeError, OSError, CheckpointError)


def run_or_exit(fn: Callable[[T], None], cfg: T) -> None:
    """`fn(cfg)`; a user error (bad field, missing file, unfit checkpoint) prints its first
    line and exits with status 2 instead of a traceback."""
    try:
        fn(cfg)
    except USER_ERRORS as err:
        print(f"error: {str(err).splitlines()[0]}", file=sys.stderr)
        sys.exit(2)
