"""What produced a run, kept beside it (`run.json`) and in its checkpoints, so a shipped
policy names the command, commit and machine that trained it."""

from __future__ import annotations

import datetime
import os
import platform
import subprocess
from pathlib import Path
from typing import Any


def provenance(command: str | None = None) -> dict[str, Any]:
    """What produced a run: the command line, the git commit of this code (with a `-dirty`
    mark when its working tree had changes; None outside a git checkout), the machine and the
    start time."""

    def git(*args: str) -> str:
        try:
            out = subprocess.run(
                ["git", *args],
                capture_output=True,
                text=True,
                timeout=10,
                check=True,
                cwd=Path(__file__).resolve().parent,  # the code's repository, not the caller's
            )
        except (OSError, subprocess.SubprocessError):
            return ""
        return out.stdout.strip()

    commit = git("rev-parse", "HEAD")
    if commit and git("status", "--porcelain", "--untracked-files=no"):
        commit += "-dirty"
    return {
        "command": command,
        "commit": commit or None,
        "machine": f"{platform.system()} {platform.machine()}, {os.cpu_count()} CPUs",
        "started": datetime.datetime.now(datetime.UTC).isoformat(timespec="seconds"),
    }
