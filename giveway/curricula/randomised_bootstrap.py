"""MA_bootstrap for the randomised episodes (ours, `curriculum.randomised_bootstrap`, off).

A policy that gives way in the nominal tunnel can fail a randomised layout from the first
step and learn to end it early (on the road the runs of sessions 33-35 learned to collide:
results/probes/README.md), so PPO never sees that layout passed. The scripted prior passes
it, and the SPEC's bootstrap is how this task shows a policy what passing looks like. Here
a second k does that for the randomised episodes of the chosen layouts only: it decays by
the bootstrap's rule on those episodes alone, while the SPEC's k and gap follow the others.
It reaches the env through its layouts' `RANDOMISED_BOOTSTRAP` slot parameters, read at
every step for the slot's episode if that episode was drawn randomised.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from giveway.config import BootstrapConfig, RandomisedBootstrapConfig
from giveway.curricula.counter import SuccessCounter
from giveway.curricula.episodes import Episode
from giveway.curricula.slots import Slots
from giveway.env import RANDOMISED_BOOTSTRAP
from giveway.sim.geometry import LAYOUTS


class RandomisedBootstrapHook:
    name = "randomised_bootstrap"

    def __init__(
        self,
        cfg: RandomisedBootstrapConfig,
        bootstrap: BootstrapConfig,
        slots: Slots,
        units: int,
        counter: SuccessCounter,
    ) -> None:
        unknown = sorted(set(cfg.layouts) - set(LAYOUTS))
        if unknown:
            raise ValueError(
                f"curriculum.randomised_bootstrap.layouts: unknown {unknown}; known: {LAYOUTS}"
            )
        if cfg.enabled and cfg.k <= 0:
            raise ValueError(f"curriculum.randomised_bootstrap.k must be > 0, got {cfg.k}")
        self.cfg, self.bootstrap, self.slots, self.counter = cfg, bootstrap, slots, counter
        self.layouts = tuple(cfg.layouts) or LAYOUTS
        self.k = np.full(units, cfg.k if cfg.enabled else 0.0)
        self._write()

    @property
    def active(self) -> np.ndarray:
        return self.k > 0

    def _write(self, unit: int | None = None) -> None:
        for layout in self.layouts:
            self.slots.set_per_unit(RANDOMISED_BOOTSTRAP[layout], self.k / self.bootstrap.k0, unit)

    def counts(self, ep: Episode) -> bool:
        """Whether `ep` is one of this curriculum's: randomised, of one of its layouts."""
        return ep.randomised and ep.layout in self.layouts

    def on_episode(self, unit: int, ep: Episode) -> None:
        if not (self.active[unit] and self.counts(ep)):
            return
        if self.counter.update(unit, ep.curriculum_success):
            k = self.k[unit] * self.bootstrap.decay
            self.k[unit] = 0.0 if k < self.bootstrap.k_min else k
            self._write(unit)

    def state_dict(self) -> dict[str, Any]:
        return {
            "enabled": self.cfg.enabled,
            "k": self.k.tolist(),
            "counter": self.counter.state_dict(),
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        """A run continued with it on picks up its k only if it was on then too; a run that
        turns it on starts it at `k` (and one that turns it off has none)."""
        if self.cfg.enabled and state.get("enabled"):
            self.k = np.asarray(state["k"], dtype=np.float64)
            self.counter.load_state_dict(state["counter"])
        self._write()
