"""MA_bootstrap: the executed action is clip(a_policy + (k / k0) a_prior) (SPEC section 5).

Each time the success rule fires for a unit, k <- decay * k; once k < k_min it is set to 0,
the unit's bootstrap is over and (in `bootstrap_gap`) its gap curriculum starts. The env
applies the mixing at every step from the `bootstrap_weight` slot parameter written here.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from giveway.config import BootstrapConfig
from giveway.curricula.counter import SuccessCounter
from giveway.curricula.episodes import Episode
from giveway.curricula.slots import Slots


class BootstrapHook:
    name = "bootstrap"

    def __init__(
        self, cfg: BootstrapConfig, slots: Slots, units: int, counter: SuccessCounter
    ) -> None:
        if cfg.k0 <= 0 or not 0 < cfg.decay < 1 or cfg.k_min < 0:
            raise ValueError(
                "curriculum.bootstrap needs k0 > 0, 0 < decay < 1 and k_min >= 0, got "
                f"k0={cfg.k0}, decay={cfg.decay}, k_min={cfg.k_min}"
            )
        self.cfg, self.slots, self.counter = cfg, slots, counter
        self.units = units
        self.k = np.full(units, cfg.k0 if cfg.enabled else 0.0)
        self._write()

    @property
    def active(self) -> np.ndarray:
        return self.k > 0

    def _write(self, unit: int | None = None) -> None:
        self.slots.set_per_unit("bootstrap_weight", self.k / self.cfg.k0, unit)

    def on_episode(self, unit: int, ep: Episode) -> None:
        if not self.active[unit]:
            return
        if self.counter.update(unit, ep.curriculum_success):
            k = self.k[unit] * self.cfg.decay
            self.k[unit] = 0.0 if k < self.cfg.k_min else k
            self._write(unit)

    def state_dict(self) -> dict[str, Any]:
        return {"k": self.k.tolist(), "counter": self.counter.state_dict()}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.k = np.asarray(state["k"], dtype=np.float64)
        self.counter.load_state_dict(state["counter"])
        self._write()
