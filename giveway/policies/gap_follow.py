"""`gap_follow`: single-robot gap navigation with no give-way rule (SPEC section 7).

A stand-in for Tidd et al.'s learned gap policy, whose code is not public: the prior's
waypoint tracker (the gap's centre line 1.5 m before and after the wall, then the goal)
with its give-way rule switched off. It is what BRW and RR add their rules to.
"""

from __future__ import annotations

from giveway.policies.prior import Prior


class GapFollow(Prior):
    name = "gap_follow"

    def __init__(self, num_envs: int, num_robots: int, dt: float = 0.1) -> None:
        super().__init__(num_envs, num_robots, dt, give_way=False)
