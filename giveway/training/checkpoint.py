"""Atomic checkpoints: written to a temporary file, then renamed over the old one, so a run
killed at any moment leaves either the previous or the new checkpoint, never half of one."""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import torch

FORMAT = "giveway-checkpoint-1"


class CheckpointError(ValueError):
    """A checkpoint that is missing, unreadable or belongs to another kind of run."""


def save_checkpoint(path: str | Path, state: dict[str, Any]) -> None:
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    tmp = path.with_name(path.name + ".tmp")
    torch.save({"format": FORMAT, **state}, tmp)
    os.replace(tmp, path)


def load_checkpoint(
    path: str | Path,
    formats: tuple[str, ...] = (FORMAT,),
    kind: str = "checkpoint",
    what: str = "a giveway training checkpoint",
) -> dict[str, Any]:
    """Read a file saved by `save_checkpoint` (or another of `formats`); every failure is
    one `CheckpointError` line naming the file."""
    path = Path(path)
    if not path.is_file():
        raise CheckpointError(f"{kind} {path} not found")
    try:
        state = torch.load(path, map_location="cpu", weights_only=False)
    except Exception as err:  # noqa: BLE001 - any unreadable file gets the same one line
        raise CheckpointError(f"{kind} {path} is unreadable: {err}") from None
    if not isinstance(state, dict) or state.get("format") not in formats:
        raise CheckpointError(f"{path} is not {what}")
    return state
