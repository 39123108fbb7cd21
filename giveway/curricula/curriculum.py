"""The curricula as one collector hook: every finished episode goes, in the order it
finished, to its unit's bootstrap hook while that bootstrap runs, else to its gap hook, so a
unit whose bootstrap ends on an episode starts its gap curriculum with the next one; at the
target gap, to the randomisation curriculum (ours, off by default); a randomised episode
also to the randomised episodes' bootstrap (ours, off by default).

Ablations (`conf/curriculum/`): `bootstrap_gap` (both), `gap_only`, `bootstrap_only` (gap
fixed at the target), `end_to_end` (neither).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from tensordict import TensorDictBase

from giveway.config import CurriculumConfig
from giveway.curricula.bootstrap import BootstrapHook
from giveway.curricula.counter import SuccessCounter
from giveway.curricula.episodes import Episode, finished_episodes
from giveway.curricula.gap import GapHook
from giveway.curricula.hooks import Hook
from giveway.curricula.randomisation import RandomisationHook
from giveway.curricula.randomised_bootstrap import RandomisedBootstrapHook
from giveway.curricula.slots import Slots

SCOPES = ("per_env", "global")
COUNTS = ("all", "nominal")
NAMES = ("bootstrap_gap", "gap_only", "bootstrap_only", "end_to_end")
PHASES = ("bootstrap", "gap", "target")


class Curriculum(Hook):
    def __init__(self, cfg: CurriculumConfig, slots: Slots) -> None:
        if cfg.scope not in SCOPES:
            raise ValueError(f"curriculum.scope: unknown scope {cfg.scope!r}; known: {SCOPES}")
        if cfg.count_episodes not in COUNTS:
            raise ValueError(
                f"curriculum.count_episodes: unknown {cfg.count_episodes!r}; known: {COUNTS}"
            )
        self.cfg, self.slots = cfg, slots
        self.units = slots.size if cfg.scope == "per_env" else 1

        def counter(rate: float | None = None) -> SuccessCounter:
            rate = cfg.window_rate if rate is None else rate
            return SuccessCounter(self.units, cfg.advance, cfg.streak, cfg.window, rate)

        self.bootstrap = BootstrapHook(cfg.bootstrap, slots, self.units, counter())
        self.gap = GapHook(cfg.gap, slots, self.units, counter())
        self.randomisation = RandomisationHook(
            cfg.randomisation, slots, self.units, counter(cfg.randomisation.window_rate)
        )
        rb = cfg.randomised_bootstrap
        self.randomised_bootstrap = RandomisedBootstrapHook(
            rb, cfg.bootstrap, slots, self.units, counter(rb.window_rate)
        )
        self.episodes: list[Episode] = []  # those of the last batch, for the loop's metrics
        self.total_episodes = 0
        self.skipped = 0  # randomised episodes left out by count_episodes=nominal

    def unit(self, slot: int) -> int:
        return slot if self.units > 1 else 0

    def on_batch_collected(self, batch: TensorDictBase) -> None:
        self.episodes = finished_episodes(batch)
        for ep in self.episodes:
            self.on_episode(ep)

    def on_episode(self, ep: Episode) -> None:
        """One finished episode: to the bootstrap while it runs, else to the gap curriculum,
        then to the randomisation curriculum; a randomised one also to its own bootstrap."""
        u = self.unit(ep.slot)
        self.randomised_bootstrap.on_episode(u, ep)
        # count_episodes=nominal: a randomised episode is left out of the bootstrap and gap
        # rules, not of the randomisation's
        skip = self.cfg.count_episodes == "nominal" and ep.randomised
        if skip and not self.gap.at_target[u]:
            self.skipped += 1
        elif self.bootstrap.active[u]:
            self.bootstrap.on_episode(u, ep)
        elif not self.gap.at_target[u]:
            self.gap.on_episode(u, ep)
        else:
            self.randomisation.on_episode(u, ep)
        self.total_episodes += 1

    @property
    def phase(self) -> np.ndarray:
        """Per unit: 0 bootstrap, 1 gap curriculum, 2 at the target gap."""
        return np.where(self.bootstrap.active, 0, np.where(self.gap.at_target, 2, 1))

    @property
    def done(self) -> bool:
        """Every unit has finished its curricula (bootstrap over, gap at the target)."""
        return bool((self.phase == 2).all())

    def log(self) -> dict[str, float]:
        k, gap, phase = self.bootstrap.k, self.gap.gap, self.phase
        c = np.maximum(self.bootstrap.counter.count, self.gap.counter.count)
        out = {
            "curriculum/k_mean": float(k.mean()),
            "curriculum/k_min": float(k.min()),
            "curriculum/k_max": float(k.max()),
            "curriculum/gap_mean": float(gap.mean()),
            "curriculum/gap_min": float(gap.min()),
            "curriculum/gap_max": float(gap.max()),
            "curriculum/C_mean": float(c.mean()),
            "curriculum/C_max": float(c.max()),
            "curriculum/gap_stale": float(self.gap.stale),
            "curriculum/skipped_randomised": float(self.skipped),
            "curriculum/phase_min": float(phase.min()),
            "curriculum/randomisation_mean": float(self.randomisation.scale.mean()),
            "curriculum/randomisation_stale": float(self.randomisation.stale),
            "curriculum/phase_mean": float(phase.mean()),
            "curriculum/randomised_k_mean": float(self.randomised_bootstrap.k.mean()),
        }
        for i, name in enumerate(PHASES):
            out[f"curriculum/share_{name}"] = float((phase == i).mean())
        return out

    def state_dict(self) -> dict[str, Any]:
        return {
            "name": self.cfg.name,
            "scope": self.cfg.scope,
            "units": self.units,
            "bootstrap": self.bootstrap.state_dict(),
            "gap": self.gap.state_dict(),
            "randomisation": self.randomisation.state_dict(),
            "randomised_bootstrap": self.randomised_bootstrap.state_dict(),
            "total_episodes": self.total_episodes,
            "skipped_randomised": self.skipped,
        }

    def load_state_dict(self, state: dict[str, Any]) -> None:
        saved = state.get("name", self.cfg.name)
        if saved != self.cfg.name:
            raise ValueError(
                f"its curriculum is {saved!r}, this run's {self.cfg.name!r} "
                "(resume_curriculum=false keeps the weights and starts this curriculum afresh)"
            )
        if state["units"] != self.units or state["scope"] != self.cfg.scope:
            raise ValueError(
                f"checkpoint curriculum has {state['units']} {state['scope']} units; this run "
                f"has {self.units} {self.cfg.scope} (env.num_envs / curriculum.scope differ)"
            )
        self.bootstrap.load_state_dict(state["bootstrap"])
        self.gap.load_state_dict(state["gap"])
        # checkpoints from before it (no state) start it afresh, as runs that had it off do
        self.randomisation.load_state_dict(state.get("randomisation", {}))
        self.randomised_bootstrap.load_state_dict(state.get("randomised_bootstrap", {}))
        self.skipped = int(state.get("skipped_randomised", 0))
        self.total_episodes = int(state.get("total_episodes", 0))


def make_curriculum(cfg: CurriculumConfig, slots: Slots) -> Curriculum:
    if cfg.name not in NAMES:
        raise ValueError(f"curriculum: unknown curriculum {cfg.name!r}; known: {list(NAMES)}")
    return Curriculum(cfg, slots)
