"""Episodes that finished in a collected batch, in the order they finished."""

from __future__ import annotations

import math
from dataclasses import dataclass

import torch
from tensordict import TensorDictBase

from giveway.sim.geometry import LAYOUTS


@dataclass(frozen=True)
class Episode:
    slot: int  # global env slot (see `Slots`)
    step: int  # index within the batch's time dimension at which it finished
    curriculum_success: bool  # every robot reached its goal, no robot-robot collision
    success: bool  # ... and no obstacle contact (the SPEC's episode success)
    robot_collision: bool
    obstacle_contact: bool
    timeout: bool
    seconds: float  # episode length
    gap_width: float = math.nan  # the gap it was drawn at (NaN: not known)
    # the randomisation share it was drawn at; -1: kept nominal by `env.randomised_fraction`
    # (NaN: not known)
    randomisation: float = math.nan
    layout: str = ""  # its layout ("tunnel", "road"; empty: not known)

    @property
    def randomised(self) -> bool:
        """Drawn with the env's randomisation (at any share); False for one kept nominal and
        for one whose share is not known."""
        return self.randomisation >= 0.0


# The training metrics logged per kind of episode when a run mixes kinds (nominal /
# randomised, tunnel / road), as f"{name}_{kind}", each the share (%) of `Episode` whose field
# is true. One table, so the loop that writes them and the analysis that reads them agree.
SPLIT_METRICS: dict[str, str] = {
    "train/goal_success": "curriculum_success",
    "train/success": "success",
    "train/robot_collision": "robot_collision",
}


def finished_episodes(batch: TensorDictBase) -> list[Episode]:
    """Every episode ending in `batch` ([..., T]: leading dims are slots, last is time),
    ordered by finishing step, then slot."""
    nxt = batch.get("next")
    done = nxt.get("done").reshape(-1, batch.shape[-1])
    slot, step = torch.nonzero(done, as_tuple=True)
    if slot.numel() == 0:
        return []
    order = torch.argsort(step * done.shape[0] + slot)
    slot, step = slot[order], step[order]

    def pick(key: tuple[str, ...]) -> list:
        return nxt.get(key).reshape(done.shape[0], done.shape[1], -1)[slot, step, 0].tolist()

    reached, collided = pick(("info", "all_reached")), pick(("info", "robot_collision"))
    contact, success = pick(("info", "obstacle_contact")), pick(("info", "success"))
    trunc, secs = pick(("truncated",)), pick(("info", "time"))
    gaps, shares = pick(("info", "gap_width")), pick(("info", "randomisation"))
    layouts = [LAYOUTS[i] for i in pick(("info", "layout"))]
    return [
        Episode(
            int(s), int(t), bool(r and not c), bool(ok), bool(c), bool(o), bool(tr), sec, g, a, lay
        )
        for s, t, r, c, o, ok, tr, sec, g, a, lay in zip(
            slot.tolist(),
            step.tolist(),
            reached,
            collided,
            contact,
            success,
            trunc,
            secs,
            gaps,
            shares,
            layouts,
            strict=True,
        )
    ]
