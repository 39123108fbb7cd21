"""The randomisation curriculum (ours, `curriculum.randomisation`): after the gap curriculum,
the share of the training randomisation an episode draws rises step by step.

A policy trained on the nominal geometry collapses when the full randomisation arrives at
once (results/probes/README.md, session 7), and one randomised from the start learns to scrape
through the narrow gap. Here the spreads grow only while the policy passes cleanly: each time
the success rule fires on the SPEC's episode success (goals reached, no contact of any kind),
the share rises one `step`, up to 1; with `window_rate_down` (window rule only), a full window
at or below that rate steps it back down, so the share follows what the policy can do
(automatic domain randomisation, one knob). It reaches the env through the `randomisation`
slot parameter, at each slot's next reset, so after a step the episodes still running (one
a slot) finish at the old share: each episode carries the share it was drawn at (the env's
("info", "randomisation"); -1 for one `env.randomised_fraction` kept nominal, which counts),
and one drawn at another share than its unit's now is not counted.
"""

from __future__ import annotations

import math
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
        self.cfg, self.slots, self.counter, self.units = cfg, slots, counter, units
        if cfg.enabled:
            self._check(cfg, counter)
        self.top = math.ceil((1.0 - cfg.start) / cfg.step - 1e-9) if cfg.enabled else 0
        self.level = np.zeros(units, dtype=np.int64)  # steps above `start`
        self.stale = 0  # episodes not counted: drawn at a share their unit had left
        self._write()

    @staticmethod
    def _check(cfg: RandomisationScheduleConfig, counter: SuccessCounter) -> None:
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

    @property
    def scale(self) -> np.ndarray:
        """Per unit, the share of the randomisation drawn (1 when the curriculum is off)."""
        if not self.cfg.enabled:
            return np.ones(self.units)
        return np.minimum(1.0, self.cfg.start + self.level * self.cfg.step)

    def _write(self, unit: int | None = None) -> None:
        self.slots.set_per_unit("randomisation", self.scale, unit)

    def _move(self, unit: int, by: int) -> None:
        self.level[unit] += by
        self._write(unit)

    def on_episode(self, unit: int, ep: Episode) -> None:
        """One finished episode of a unit at the target gap."""
        if not self.cfg.enabled:
            return
        # drawn at another share: before the last step (one kept nominal by
        # `env.randomised_fraction`, -1, is the same at any share and counts; NaN: not known,
        # counted)
        if ep.randomised and abs(ep.randomisation - self.scale[unit]) > 1e-4:
            self.stale += 1
            return
        down = self.cfg.window_rate_down
        if self.level[unit] >= self.top and down is None:
            return
        if self.counter.update(unit, ep.success):
            if self.level[unit] < self.top:
                self._move(unit, +1)
            return
        recent, window = self.counter.recent[unit], self.counter.window
        if down is not None and self.level[unit] > 0 and len(recent) == window:
            if sum(recent) <= math.floor(down * window + 1e-9):
                recent.clear()
                self.counter.count[unit] = 0
                self._move(unit, -1)

    def state_dict(self) -> dict[str, Any]:
        return {
            "enabled": self.cfg.enabled,
            "scale": self.scale.tolist(),
            "stale": self.stale,
            "counter": self.counter.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """A run continued with the curriculum on picks up its share only if it was on then
        too (on this run's grid of `start` and `step`); otherwise it starts at `start`."""
        if not (self.cfg.enabled and state.get("enabled")):
            return
        was = np.asarray(state["scale"], dtype=np.float64)
        steps = np.ceil((was - self.cfg.start) / self.cfg.step - 1e-9)  # off-grid: up
        self.level = np.clip(steps, 0, self.top)
        self.level = self.level.astype(np.int64)
        stale = state.get("stale", 0)  # a list in older checkpoints: a countdown, not a count
        self.stale = stale if isinstance(stale, int) else 0
        self.counter.load_state_dict(state["counter"])
        self._write()
