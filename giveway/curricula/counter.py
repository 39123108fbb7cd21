"""The curriculum success counter C and the rule that says when a curriculum steps.

`consecutive` (the paper): C += 1 on a curriculum success, C = 0 on any other ending; the
rule fires when C reaches `streak`. `window`: fires when the success rate over the last
`window` finished episodes reaches `window_rate`; the window is cleared after each step.
Either way, C and the window restart after the rule fires. One counter per unit: per env
slot (`per_env`) or one for all (`global`).
"""

from __future__ import annotations

import math
from collections import deque
from typing import Any

import numpy as np

RULES = ("consecutive", "window")


class SuccessCounter:
    def __init__(
        self,
        units: int,
        rule: str = "consecutive",
        streak: int = 5,
        window: int = 100,
        window_rate: float = 0.8,
    ) -> None:
        if rule not in RULES:
            raise ValueError(f"curriculum.advance: unknown rule {rule!r}; known: {list(RULES)}")
        if streak < 1 or window < 1 or not 0 < window_rate <= 1:
            raise ValueError(
                "curriculum.streak and curriculum.window must be >= 1, "
                "curriculum.window_rate in (0, 1]"
            )
        self.rule, self.streak, self.window, self.rate = rule, streak, window, window_rate
        self.count = np.zeros(units, dtype=np.int64)
        self.recent: list[deque[bool]] = [deque(maxlen=window) for _ in range(units)]

    def update(self, unit: int, success: bool) -> bool:
        """Count one finished episode of `unit`; True when the rule fires (then restart)."""
        self.count[unit] = self.count[unit] + 1 if success else 0
        self.recent[unit].append(success)
        if self.rule == "consecutive":
            fired = self.count[unit] >= self.streak
        else:
            q = self.recent[unit]
            # whole episodes: 0.29 x 100 must mean 29, not 28.999...
            fired = len(q) == self.window and sum(q) >= math.ceil(self.rate * self.window - 1e-9)
        if fired:
            self.count[unit] = 0
            self.recent[unit].clear()
        return bool(fired)

    def state_dict(self) -> dict[str, Any]:
        return {"count": self.count.tolist(), "recent": [list(q) for q in self.recent]}

    def load_state_dict(self, state: dict[str, Any]) -> None:
        self.count = np.asarray(state["count"], dtype=np.int64)
        self.recent = [deque(q, maxlen=self.window) for q in state["recent"]]
