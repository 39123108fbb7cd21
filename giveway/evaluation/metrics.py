"""Per-trial outcomes and the per-gap rows of the paper's Table I (SPEC section 8).

Counting rules, each over a whole trial: `success` = every robot reached its goal with no
robot-robot collision and no obstacle contact; RC = trials with a robot-robot collision; OC =
trials in which any robot touched an obstacle (a trial can count in both); timeouts = trials
cut at the time limit. The leader is the first robot to reach its goal, the follower the last
(the second, with two robots); their times to goal, mean and sample std (ddof = 1), and the
follower's delay TTG_F - TTG_L are over successful trials only. `min_separation` is a trial's
smallest footprint clearance between any two robots (the SAT separating distance: 0 or less
at contact), averaged over all trials. `opening_clearance` is a trial's tightest clearance of
any robot to the gap's edges while inside the gap wall (`sim.geometry.opening_clearance`:
position and heading in one number; 0.035 m a side for a centred, straight robot at 0.85 m);
its row value is the median over successful trials, how much room the clean passes left.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass, field

import numpy as np

ROW_FIELDS = (
    "gap",
    "trials",
    "success",
    "robot_collisions",
    "obstacle_collisions",
    "timeouts",
    "ttg_leader_mean",
    "ttg_leader_std",
    "ttg_follower_mean",
    "ttg_follower_std",
    "follower_delay_mean",
    "min_separation_mean",
    "opening_clearance_median",
)


@dataclass
class Trial:
    """One finished episode. `ttg` per robot in seconds (NaN: never arrived)."""

    slot: int
    index: int  # the slot's episode number: (slot, index) names the same draw for every method
    success: bool
    robot_collision: bool
    obstacle_contact: bool
    timeout: bool
    ttg: list[float]
    min_separation: float = math.inf  # inf with a single robot
    opening_clearance: float = math.inf  # inf when no robot entered a gap wall (the road)
    trajectory: dict[str, np.ndarray] | None = field(default=None, repr=False)

    @property
    def leader_ttg(self) -> float:
        return float(np.nanmin(self.ttg)) if not np.isnan(self.ttg).all() else math.nan

    @property
    def follower_ttg(self) -> float:
        return float(np.nanmax(self.ttg)) if not np.isnan(self.ttg).all() else math.nan

    def as_dict(self) -> dict:
        out = asdict(self)
        out.pop("trajectory")
        out["ttg"] = [None if math.isnan(t) else t for t in self.ttg]
        if not math.isfinite(self.min_separation):  # one robot: no pair to measure
            out["min_separation"] = None
        if not math.isfinite(self.opening_clearance):
            out["opening_clearance"] = None
        return out


def _mean_std(values: list[float]) -> tuple[float | None, float | None]:
    if not values:
        return None, None
    std = float(np.std(values, ddof=1)) if len(values) > 1 else None  # undefined for one
    return float(np.mean(values)), std


def summarise(gap: float, trials: list[Trial]) -> dict:
    """The row of one gap, with the README's JSON schema (None where nothing is defined)."""
    if not trials:
        raise ValueError("summarise(): no trials")
    ok = [t for t in trials if t.success]
    lead, foll = [t.leader_ttg for t in ok], [t.follower_ttg for t in ok]
    lead_m, lead_s = _mean_std(lead)
    foll_m, foll_s = _mean_std(foll)
    delay, _ = _mean_std([f - lead for f, lead in zip(foll, lead, strict=True)])
    seps = [t.min_separation for t in trials if math.isfinite(t.min_separation)]
    room = [t.opening_clearance for t in ok if math.isfinite(t.opening_clearance)]
    return {
        "gap": float(gap),
        "trials": len(trials),
        "success": 100.0 * len(ok) / len(trials),
        "robot_collisions": sum(t.robot_collision for t in trials),
        "obstacle_collisions": sum(t.obstacle_contact for t in trials),
        "timeouts": sum(t.timeout for t in trials),
        "ttg_leader_mean": lead_m,
        "ttg_leader_std": lead_s,
        "ttg_follower_mean": foll_m,
        "ttg_follower_std": foll_s,
        "follower_delay_mean": delay,
        "min_separation_mean": float(np.mean(seps)) if seps else None,
        "opening_clearance_median": float(np.median(room)) if room else None,
    }
