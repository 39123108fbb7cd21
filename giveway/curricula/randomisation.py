"""The randomisation curriculum (ours, `curriculum.randomisation`): after the gap curriculum,
the share of the training randomisation an episode draws rises step by step.

A policy trained on the nominal geometry collapses when the full randomisation arrives at
once (results/probes/README.md, session 7), and one randomised from the start learns to scrape
through the narrow gap. Here the spreads grow only while the policy passes cleanly: each time
the success rule fires on the SPEC's episode success (goals reached, no contact of any kind),
the scale rises by `step`, up to 1; with `window_rate_down` (window rule only), a full window
at or below that rate steps it back down, so the share follows what the policy can do
(automatic domain randomisation, one knob). It reaches the env through the `randomisation`
slot parameter, at each slot's next reset.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from giveway.config import RandomisationScheduleConfig
from giveway.curricula.counter import SuccessCounter
from giveway.curricula.episodes import Episode
from giveway.curricula.slots import Slots


class RandomisationHook:
    name = "randomisation"

    def __init__(
        self, cfg: RandomisationScheduleConfig, slots: Slots, units: int, counter: SuccessCounter
    ) -> None:
        if not (0.0 <= cfg.start <= 1.0 and 0.0 < cfg.step <= 1.0):
            raise ValueError(
                "curriculum.randomisation needs 0 <= start <= 1 and 0 < step <= 1, got "
                f"start={cfg.start}, step={cfg.step}"
            )
        down = cfg.window_rate_down
        if down is not None and (counter.rule != "window" or not 0.0 <= down < counter.rate):
            raise ValueError(
                "curriculum.randomisation.window_rate_down needs curriculum.advance=window and "
                f"0 <= window_rate_down < the rate up ({counter.rate}), got {down}"
            )
        self.cfg, self.slots, self.counter = cfg, slots, counter
        first = cfg.start if cfg.enabled else 1.0  # off: the env's randomisation in full
        self.scale = np.full(units, first, dtype=np.float64)
        self._write()

    def _write(self, unit: int | None = None) -> None:
        self.slots.set_per_unit("randomisation", self.scale, unit)

    def on_episode(self, unit: int, ep: Episode) -> None:
        """One finished episode of a unit at the target gap."""
        if not self.cfg.enabled:
            return
        down = self.cfg.window_rate_down
        if self.scale[unit] >= 1.0 and down is None:
            return
        if self.counter.update(unit, ep.success):
            self.scale[unit] = min(1.0, round(self.scale[unit] + self.cfg.step, 6))
            self._write(unit)
            return
        recent = self.counter.recent[unit]
        if down is not None and len(recent) == self.counter.window:
            if sum(recent) <= down * self.counter.window:
                self.scale[unit] = max(self.cfg.start, round(self.scale[unit] - self.cfg.step, 6))
                recent.clear()
                self.counter.count[unit] = 0
                self._write(unit)

    def state_dict(self) -> dict[str, Any]:
        return {"scale": self.scale.tolist(), "counter": self.counter.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        if not self.cfg.enabled:  # a run continued without it draws the env's randomisation
            return
        self.scale = np.asarray(state["scale"], dtype=np.float64)
        self.counter.load_state_dict(state["counter"])
        self._write()
