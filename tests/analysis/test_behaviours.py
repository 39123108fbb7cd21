"""Behaviour detectors: hand-made trajectories, one positive and the near misses per rule,
and a real RR episode."""

import math

import numpy as np
import pytest

from giveway.analysis.behaviours import BEHAVIOURS, Behaviour, detect, frequencies

DT = 0.1
Segment = tuple[float, float, float]  # (v m/s, w rad/s, seconds)


def drive(
    starts: list[tuple[float, float, float]],
    *scripts: list[Segment],
    parked: tuple[int, ...] = (),
) -> dict[str, np.ndarray]:
    """A trajectory of unicycles: robot r starts at starts[r] = (x, y, yaw) and runs its
    script of (v, w, seconds) segments; shorter scripts stand still at the end. As in the
    harness, frame t's velocity is what moved the robot from frame t-1 (frame 0 stands)."""
    cmds = [
        np.concatenate([np.tile([v, w], (round(s / DT), 1)) for v, w, s in sc]) for sc in scripts
    ]
    n, r = max(len(c) for c in cmds), len(starts)
    cmd = np.zeros((n, r, 2))
    for i, c in enumerate(cmds):
        cmd[: len(c), i] = c
    pose = np.zeros((n + 1, r, 3))
    pose[0] = starts
    for t in range(n):
        x, y, yaw = pose[t, :, 0], pose[t, :, 1], pose[t, :, 2]
        v, w = cmd[t, :, 0], cmd[t, :, 1]
        pose[t + 1] = np.stack(
            [x + v * np.cos(yaw) * DT, y + v * np.sin(yaw) * DT, yaw + w * DT], -1
        )
    velocity = np.concatenate([np.zeros((1, r, 2)), cmd])
    reached = np.zeros((n + 1, r), dtype=bool)
    reached[:, list(parked)] = True
    return {
        "time": np.arange(n + 1) * DT,
        "pose": pose,
        "velocity": velocity,
        "action": np.concatenate([cmd, np.zeros((1, r, 2))]),
        "reached": reached,
        "goal": np.tile([4.0, 0.0], (n + 1, r, 1)),
        "contact": np.zeros((n + 1, r), dtype=bool),
    }


def found(traj: dict[str, np.ndarray], name: str, gap_offset: float = 0.0) -> list[Behaviour]:
    return [b for b in detect(traj, gap_offset) if b.name == name]


def roles(bs: list[Behaviour]) -> list[tuple[int, int | None]]:
    return [(b.robot, b.other) for b in bs]


# give-way --------------------------------------------------------------------------------


def test_give_way_names_the_yielder_and_the_leader():
    traj = drive(
        [(-4.0, 1.0, 0.0), (-4.0, -1.0, 0.0)],
        [(-0.5, 0.0, 1.0), (0.0, 0.0, 4.0), (0.75, 0.0, 8.0)],  # backs off, waits, goes
        [(0.75, 0.0, 10.0)],  # takes the gap at ~5.4 s
    )
    (b,) = found(traj, "give_way")
    assert (b.robot, b.other) == (0, 1)
    assert b.start == pytest.approx(0.1) and b.end == pytest.approx(5.4)


def test_no_give_way_when_the_other_is_far_or_nobody_yields():
    far = drive(
        [(-8.0, 1.5, 0.0), (-4.0, 0.0, 0.0)],
        [(-0.5, 0.0, 1.0), (0.0, 0.0, 4.0), (0.75, 0.0, 14.0)],
        [(0.75, 0.0, 10.0)],
    )
    assert found(far, "give_way") == []
    both_go = drive([(-4.5, 1.0, 0.0), (-4.0, -1.0, 0.0)], [(0.75, 0.0, 10.0)], [(0.75, 0.0, 10.0)])
    assert found(both_go, "give_way") == []


# close call ------------------------------------------------------------------------------


def test_close_call_is_a_brief_reverse_next_to_the_other():
    traj = drive(
        [(-4.0, 0.6, 0.0), (-4.0, -0.6, 0.0)],
        [(-0.5, 0.0, 1.0), (0.5, 0.0, 4.0)],
        [(0.5, 0.0, 5.0)],
    )
    (b,) = found(traj, "close_call")
    assert (b.robot, b.other) == (0, 1)
    assert (b.start, b.end) == pytest.approx((0.1, 1.1))


def test_a_long_reverse_or_a_distant_other_is_no_close_call():
    long = drive([(-4.0, 0.6, 0.0), (-4.0, -0.6, 0.0)], [(-0.5, 0.0, 3.0)], [(0.5, 0.0, 5.0)])
    assert found(long, "close_call") == []
    far = drive([(-4.0, 1.5, 0.0), (-4.0, -1.5, 0.0)], [(-0.5, 0.0, 1.0)], [(0.5, 0.0, 5.0)])
    assert found(far, "close_call") == []


# following -------------------------------------------------------------------------------


def test_following_is_passing_the_gap_right_behind_the_leader():
    traj = drive([(-2.0, 0.0, 0.0), (-4.55, 0.0, 0.0)], [(0.75, 0.0, 8.0)], [(0.75, 0.0, 10.0)])
    (b,) = found(traj, "following")
    assert (b.robot, b.other) == (1, 0)
    assert (b.start, b.end) == pytest.approx((2.7, 6.1))


def test_no_following_when_much_later_or_beside():
    late = drive([(-2.0, 0.0, 0.0), (-8.0, 0.0, 0.0)], [(0.75, 0.0, 8.0)], [(0.75, 0.0, 14.0)])
    assert found(late, "following") == []  # 8 s after the leader: it went on its own
    beside = drive([(-2.0, 0.0, 0.0), (-2.3, 2.5, 0.0)], [(0.75, 0.0, 8.0)], [(0.75, 0.0, 8.0)])
    assert found(beside, "following") == []


# cooperative reverse ---------------------------------------------------------------------


def test_cooperative_reverse_is_the_follower_backing_off_with_the_leader():
    traj = drive(
        [(-1.5, 0.0, 0.0), (-4.0, 0.0, 0.0)],
        [(-0.5, 0.0, 2.0), (0.5, 0.0, 4.0)],
        [(-0.5, 0.0, 2.0), (0.5, 0.0, 4.0)],
    )
    (b,) = found(traj, "cooperative_reverse")
    assert (b.robot, b.other) == (1, 0)
    assert b.end - b.start == pytest.approx(2.0)


def test_no_cooperative_reverse_for_a_brief_overlap_or_side_by_side():
    brief = drive(
        [(-1.5, 0.0, 0.0), (-4.0, 0.0, 0.0)],
        [(-0.5, 0.0, 2.0)],
        [(0.0, 0.0, 1.7), (-0.5, 0.0, 1.3)],  # overlaps the leader's reverse for 0.3 s
    )
    assert found(brief, "cooperative_reverse") == []
    side = drive([(-4.0, 1.0, 0.0), (-4.0, -1.0, 0.0)], [(-0.5, 0.0, 2.0)], [(-0.5, 0.0, 2.0)])
    assert found(side, "cooperative_reverse") == []


# gap alignment ---------------------------------------------------------------------------

TURN_31 = [(0.0, -math.radians(31.0), 1.0), (0.5, 0.0, 4.0)]


def test_gap_alignment_is_a_sharp_turn_next_to_the_gap():
    (b,) = found(drive([(-1.0, 0.5, 0.3)], TURN_31), "gap_alignment")
    assert b.robot == 0 and b.other is None
    assert (b.start, b.end) == pytest.approx((0.0, 1.0))


def test_no_gap_alignment_far_away_for_small_turns_or_after_passing():
    assert found(drive([(-4.0, 0.0, 0.3)], TURN_31), "gap_alignment") == []
    small = [(0.0, -math.radians(25.0), 1.0), (0.5, 0.0, 4.0)]
    assert found(drive([(-1.0, 0.5, 0.3)], small), "gap_alignment") == []
    after = drive([(-0.5, 0.0, 0.0)], [(0.75, 0.0, 2.0), (0.0, 0.75, 1.0)])  # 43 deg at x=1
    assert found(after, "gap_alignment") == []


def test_gap_alignment_measures_from_the_offset_gap():
    traj = drive([(-1.0, 2.5, 0.3)], TURN_31)
    assert found(traj, "gap_alignment") == []
    assert len(found(traj, "gap_alignment", gap_offset=2.0)) == 1


# stopping --------------------------------------------------------------------------------


def test_stopping_is_waiting_behind_a_stopped_robot():
    traj = drive(
        [(-1.5, 0.0, 0.0), (-4.0, 0.0, 0.0)],
        [(0.0, 0.0, 6.0)],
        [(0.5, 0.0, 1.0), (0.0, 0.0, 2.5), (0.5, 0.0, 1.0)],
    )
    (b,) = found(traj, "stopping")
    assert (b.robot, b.other) == (1, 0)
    assert (b.start, b.end) == pytest.approx((1.1, 3.6))


def test_no_stopping_for_a_short_stop_or_a_moving_leader():
    short = drive(
        [(-1.5, 0.0, 0.0), (-4.0, 0.0, 0.0)],
        [(0.0, 0.0, 6.0)],
        [(0.5, 0.0, 1.0), (0.0, 0.0, 1.5), (0.5, 0.0, 2.0)],  # then stands 1 s: short too
    )
    assert found(short, "stopping") == []
    moving = drive(
        [(-1.5, 0.0, 0.0), (-4.0, 0.0, 0.0)],
        [(0.3, 0.0, 6.0)],
        [(0.5, 0.0, 1.0), (0.0, 0.0, 2.5), (0.5, 0.0, 1.0)],
    )
    assert found(moving, "stopping") == []


# cooperative rotating --------------------------------------------------------------------

ROTATING_STARTS = [(-3.0, 1.5, 0.6), (-4.5, -1.0, 0.22)]
LEADER_TURNS = [(0.0, -0.75, 1.4), (0.75, 0.0, 6.0)]  # from 61 deg off the gap to facing it


def test_cooperative_rotating_leader_turns_to_the_gap_follower_keeps_off():
    traj = drive(ROTATING_STARTS, LEADER_TURNS, [(0.0, 0.0, 3.0), (0.75, 0.0, 8.0)])
    (b,) = found(traj, "cooperative_rotating")
    assert (b.robot, b.other) == (1, 0)
    assert roles(found(traj, "following")) == [(1, 0)]


def test_no_cooperative_rotating_without_the_turn_or_if_the_follower_backs_off():
    no_turn = drive(
        [(-3.0, 1.5, math.atan2(-1.5, 3.0)), ROTATING_STARTS[1]],
        [(0.0, 0.0, 1.4), (0.75, 0.0, 6.0)],
        [(0.0, 0.0, 3.0), (0.75, 0.0, 8.0)],
    )
    assert roles(found(no_turn, "following")) == [(1, 0)]
    assert found(no_turn, "cooperative_rotating") == []
    backs_off = drive(
        ROTATING_STARTS,
        LEADER_TURNS,
        [(0.0, 0.0, 1.0), (-0.3, 0.0, 1.0), (0.0, 0.0, 1.0), (0.75, 0.0, 8.0)],
    )
    assert roles(found(backs_off, "following")) == [(1, 0)]
    assert found(backs_off, "cooperative_rotating") == []


# oscillation -----------------------------------------------------------------------------


def fr(seconds: float, n: int, v: float = 0.3) -> list[Segment]:
    """n alternating forward/reverse segments of `seconds` each, forward first."""
    return [(v if k % 2 == 0 else -v, 0.0, seconds) for k in range(n)]


def test_oscillation_is_three_alternations_within_five_seconds():
    (b,) = found(drive([(-4.0, 0.0, 0.0)], fr(0.5, 4)), "oscillation")
    assert b.robot == 0
    assert (b.start, b.end) == pytest.approx((0.6, 1.6))


def test_no_oscillation_for_two_alternations_noise_or_slow_alternations():
    assert found(drive([(-4.0, 0.0, 0.0)], fr(0.5, 3)), "oscillation") == []
    blips = [(0.3, 0.0, 1.0)] + [(-0.3, 0.0, 0.1), (0.3, 0.0, 0.5)] * 4  # one-frame reverses
    assert found(drive([(-4.0, 0.0, 0.0)], blips), "oscillation") == []
    creep = fr(0.5, 6, v=0.04)  # below the speed threshold
    assert found(drive([(-4.0, 0.0, 0.0)], creep), "oscillation") == []
    assert found(drive([(-4.0, 0.0, 0.0)], fr(3.0, 4)), "oscillation") == []


# parked robots, API ----------------------------------------------------------------------


def test_a_parked_robot_does_nothing():
    assert detect(drive([(-1.0, 0.5, 0.3)], fr(0.5, 6) + TURN_31, parked=(0,))) == []


def test_frequencies_count_trajectories_not_events():
    osc = drive([(-4.0, 0.0, 0.0)], fr(0.5, 12))  # several oscillation windows, one trajectory
    calm = drive([(-4.0, 0.0, 0.0)], [(0.5, 0.0, 3.0)])
    freq = frequencies([osc, calm], [0.0, 0.0])
    assert tuple(freq) == BEHAVIOURS
    assert freq["oscillation"] == 50.0
    assert sum(freq.values()) == 50.0
    with pytest.raises(ValueError, match="offsets"):
        frequencies([osc, calm], [0.0])
    with pytest.raises(ValueError):
        frequencies([])


def test_bad_input_is_refused():
    traj = drive([(-4.0, 0.0, 0.0)], [(0.5, 0.0, 1.0)])
    with pytest.raises(ValueError, match="velocity"):
        detect({k: v for k, v in traj.items() if k != "velocity"})
    with pytest.raises(ValueError, match="unknown behaviour"):
        Behaviour("dancing", 0, 0.0, 1.0)


# a real episode --------------------------------------------------------------------------


def test_detect_runs_on_a_recorded_rr_episode():
    from giveway.config import NoiseConfig
    from giveway.env import GiveWayEnv
    from giveway.evaluation.harness import run_trials
    from giveway.policies.base import ControllerPolicy
    from giveway.policies.rules import RR

    env = GiveWayEnv(
        num_envs=1, num_robots=2, gap_width=1.5, seed=0, noise=NoiseConfig(name="none", dropout=0.0)
    )
    try:
        (trial,) = run_trials(env, ControllerPolicy(RR(1, 2)), 1, record=True)
    finally:
        env.close()
    found_ = detect(trial.trajectory)
    t_end = float(trial.trajectory["time"][-1])
    for b in found_:
        assert b.name in BEHAVIOURS
        assert b.robot in (0, 1) and b.other in (None, 0, 1) and b.other != b.robot
        assert 0.0 <= b.start <= b.end <= t_end + 0.1 + 1e-6
    assert len([b for b in found_ if b.name == "give_way"]) <= 1  # one of two passes first
