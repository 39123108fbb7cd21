"""Table I's metrics on hand-made trials."""

import math

import numpy as np
import pytest

from giveway.evaluation.metrics import ROW_FIELDS, Trial, summarise
from giveway.evaluation.tables import cell, table1


def trial(success=True, rc=False, oc=False, timeout=False, ttg=(10.0, 12.0), sep=0.5):
    return Trial(0, 0, success, rc, oc, timeout, list(ttg), sep)


def test_leader_is_first_to_arrive_follower_last_whatever_the_robot_order():
    t = trial(ttg=(14.0, 9.0))
    assert t.leader_ttg == 9.0 and t.follower_ttg == 14.0
    row = summarise(1.0, [t, trial(ttg=(10.0, 13.0))])
    assert row["ttg_leader_mean"] == pytest.approx(9.5)
    assert row["ttg_follower_mean"] == pytest.approx(13.5)
    assert row["follower_delay_mean"] == pytest.approx(((14 - 9) + (13 - 10)) / 2)
    assert row["ttg_leader_std"] == pytest.approx(np.std([9.0, 10.0], ddof=1))


def test_rc_and_oc_count_trials_and_times_use_successes_only():
    trials = [
        trial(),
        trial(success=False, rc=True, oc=True, ttg=(5.0, math.nan), sep=-0.01),
        trial(success=False, oc=True, ttg=(30.0, 39.0)),
        trial(success=False, timeout=True, ttg=(11.0, math.nan)),
    ]
    row = summarise(0.85, trials)
    assert list(row) == list(ROW_FIELDS)
    assert row["trials"] == 4 and row["success"] == 25.0
    assert (row["robot_collisions"], row["obstacle_collisions"], row["timeouts"]) == (1, 2, 1)
    assert row["ttg_leader_mean"] == 10.0 and row["ttg_follower_mean"] == 12.0
    assert row["ttg_leader_std"] is None  # one successful trial: no sample std
    assert row["min_separation_mean"] == pytest.approx((0.5 - 0.01 + 0.5 + 0.5) / 4)
    assert cell(row) == "25 (1 RC, 2 OC, 1 TO)"


def test_no_success_leaves_times_undefined_and_single_robots_no_separation():
    row = summarise(1.5, [trial(success=False, rc=True, ttg=(math.nan, math.nan), sep=math.inf)])
    assert row["ttg_leader_mean"] is None and row["follower_delay_mean"] is None
    assert row["min_separation_mean"] is None
    with pytest.raises(ValueError):
        summarise(1.5, [])


def test_opening_clearance_is_the_median_of_the_clean_passes():
    trials = [trial(), trial(), trial(), trial(success=False, oc=True)]
    for t, room in zip(trials, (0.01, 0.02, 0.03, 0.0), strict=True):
        t.opening_clearance = room
    assert summarise(0.85, trials)["opening_clearance_median"] == pytest.approx(0.02)
    from giveway.evaluation.tables import per_gap_table

    row = summarise(0.85, trials)
    assert per_gap_table({"rows": [row]}).splitlines()[-1].endswith("| 2.0 |")  # in cm
    row.pop("opening_clearance_median")  # a results file from before it existed
    assert per_gap_table({"rows": [row]}).splitlines()[-1].endswith("| – |")
    never = trial()  # no robot entered a gap wall (the road): no value, and null in JSON
    assert summarise(1.5, [never])["opening_clearance_median"] is None
    assert never.as_dict()["opening_clearance"] is None


def test_table1_puts_the_papers_cells_under_ours():
    res = {"method": "brw", "rows": [summarise(g, [trial()]) for g in (1.5, 1.0, 0.85)]}
    text = table1([res])
    assert "| brw | 100 | 100 | 100 | 10.0 & 12.0 | 2.0 |" in text
    assert "*85 (15 OC)*" in text
