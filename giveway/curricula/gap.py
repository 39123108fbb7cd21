"""The gap curriculum: 2.0 -> 1.0 m by 0.1, then -> 0.85 m by 0.05 (SPEC section 5).

A unit's gap curriculum runs once its bootstrap is over (or from the start without one);
each time the success rule fires the gap narrows one step. The new width reaches the env
through the `gap_width` slot parameter and applies at each slot's next reset, so the
episodes still running when the rule fires were drawn at the wider gap; with
`curriculum.gap.skip_stale` they are not counted at the new width.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from giveway.config import GapScheduleConfig
from giveway.curricula.counter import SuccessCounter
from giveway.curricula.episodes import Episode
from giveway.curricula.slots import Slots


def gap_schedule(cfg: GapScheduleConfig) -> list[float]:
    """Every width the curriculum visits, from `start` to `target` inclusive."""
    if cfg.coarse_step <= 0 or cfg.fine_step <= 0:  # the list would never end
        raise ValueError(
            "curriculum.gap.coarse_step and .fine_step must be > 0, got "
            f"{cfg.coarse_step} and {cfg.fine_step}"
        )
    gaps = [round(cfg.start, 6)]
    while gaps[-1] > cfg.target + 1e-9:
        step = cfg.coarse_step if gaps[-1] > cfg.coarse_until + 1e-9 else cfg.fine_step
        gaps.append(round(max(cfg.target, gaps[-1] - step), 6))
    return gaps


class GapHook:
    name = "gap"

    def __init__(
        self, cfg: GapScheduleConfig, slots: Slots, units: int, counter: SuccessCounter
    ) -> None:
        if cfg.target <= 0 or cfg.start < cfg.target:
            raise ValueError("curriculum.gap needs 0 < target <= start")
        self.cfg, self.slots, self.counter, self.units = cfg, slots, counter, units
        self.schedule = gap_schedule(cfg) if cfg.enabled else [cfg.target]
        self.level = np.zeros(units, dtype=np.int64)  # index into the schedule
        self.stale = 0  # episodes that ran at a width the unit had left (skipped: skip_stale)
        self._write()

    @property
    def gap(self) -> np.ndarray:
        return np.asarray(self.schedule)[self.level]

    @property
    def at_target(self) -> np.ndarray:
        return self.level == len(self.schedule) - 1

    def _write(self, unit: int | None = None) -> None:
        self.slots.set_per_unit("gap_width", self.gap, unit)

    def on_episode(self, unit: int, ep: Episode) -> None:
        if self.at_target[unit]:
            return
        width = self.schedule[self.level[unit]]  # not `self.gap`: it builds every unit's array
        if abs(ep.gap_width - width) > 1e-4:  # drawn before the last step (NaN: not known)
            self.stale += 1
            if self.cfg.skip_stale:
                return
        if self.counter.update(unit, ep.curriculum_success):
            self.level[unit] += 1
            self._write(unit)

    def state_dict(self) -> dict[str, Any]:
        return {
            "level": self.level.tolist(),
            "counter": self.counter.state_dict(),
            "stale": self.stale,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """Levels are saved as indices into the saved run's schedule; a schedule that differs
        in length (other steps, start or target) cannot place them."""
        level = np.asarray(state["level"], dtype=np.int64)
        if level.size and (level.min() < 0 or level.max() >= len(self.schedule)):
            raise ValueError(
                f"its gap curriculum stood at step {int(level.max())}, past this run's "
                f"{len(self.schedule)}-width schedule (curriculum.gap or the curriculum differ; "
                "resume_curriculum=false starts it afresh)"
            )
        self.level = level
        self.counter.load_state_dict(state["counter"])
        self.stale = int(state.get("stale", 0))
        self._write()
