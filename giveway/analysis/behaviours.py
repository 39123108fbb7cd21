"""Label the paper's emergent behaviours (Figs. 6 and 7) in a recorded trajectory, by rule.

The input is what `run_trials(..., record=True)` keeps in `Trial.trajectory`: time [T], pose
[T, R, 3] (world x, y, yaw; the gap wall's mid-plane is x = 0, its gap centred on y =
`gap_offset`), velocity [T, R, 2] measured (v, w), reached [T, R], one frame per control step.
Motion is read from the measured velocity, not the commanded action: a reverse the robot was
asked for but did not carry out (blocked, still braking) is not a reverse. A robot that has
reached its goal is parked: it shows nothing, though others may still wait behind it.

Shared definitions (thresholds are the capitalised module constants):

- sustained: a run of consecutive frames lasting >= SUSTAIN (0.2 s, two frames), so one noisy
  sample is not a motion. A run of n frames lasts n * dt.
- reversing: v < -MOVE_SPEED, sustained; forward: v > MOVE_SPEED, sustained. MOVE_SPEED
  (0.05 m/s) is the rules' own "standing still" speed (`policies/rules.py`).
- stopped: |v| < MOVE_SPEED and |w| < MOVE_SPEED (rad/s): turning on the spot is manoeuvring,
  not waiting.
- distance: between robot centres. The other robot is near when within INTERACTION_RANGE.
- ahead: robot j is ahead of robot i when j's centre, in i's frame, lies within AHEAD_CONE of
  i's heading (side by side is about 90 degrees off, so it is not "ahead").
- passing the gap: the first frame whose centre has x > 0; earlier frames are "before the
  gap". Of a pair, the robot that passes first is the leader; a robot that never passes has
  no passing time.

Rules, each its own function (robot: who shows it; other: the other robot, the leader where
the rule names one):

- give_way (robot = yielder, other = leader): the leader passes the gap before the yielder
  (or the yielder never passes), and before the leader passes, the yielder reverses or stays
  stopped for >= YIELD_STOP while the leader is near. From that first yield to the leader's
  passing.
- close_call: a reverse lasting < CLOSE_CALL_MAX during which the other robot comes within
  CLOSE_CALL_RANGE at some frame. The reverse's span.
- following (robot = follower, other = leader): both pass the gap, the follower within
  FOLLOW_WINDOW after the leader, and when the leader passes, the leader is ahead of the
  follower (the follower is trailing it, not beside it). From the leader's passing to the
  follower's.
- cooperative_reverse (robot = follower, other = leader): both reverse at once for
  >= CO_REVERSE_OVERLAP while the other is ahead of the robot and near. The overlap.
- gap_alignment: before passing, while its centre is within ALIGN_RANGE of the gap centre,
  the robot's heading sweeps through more than ALIGN_TURN (max - min of the unwrapped yaw
  over each such stretch). From the earlier extreme heading to the later.
- stopping (robot = waiting robot, other = the one in front): the robot stays stopped for
  more than STOP_MIN while the other is stopped (or parked), ahead of it and near. The stop.
- cooperative_rotating (robot = follower, other = leader): the pair shows following, and
  before passing the leader turns towards the gap: its heading error to the gap centre falls
  by more than ROTATE_TURN within ROTATE_WINDOW (only counted farther than AIM_MIN_DISTANCE
  from the gap centre, where that bearing is well defined); from the turn's start to the
  leader's passing the follower holds its distance: never within HOLD_DISTANCE, never
  reversing. From the turn's start to the follower's passing.
- oscillation: OSC_ALTERNATIONS or more forward/reverse alternations (a sustained forward run
  followed by a sustained reverse, or back; stops in between do not break the sequence)
  within OSC_WINDOW. From the first to the last alternation of merged windows.

Two-robot rules run over every ordered pair, so R = 1 finds only gap_alignment and
oscillation, and R > 2 is pairwise.
"""

from __future__ import annotations

import math
from collections.abc import Callable, Mapping, Sequence
from dataclasses import dataclass

import numpy as np

Trajectory = Mapping[str, np.ndarray]

BEHAVIOURS: tuple[str, ...] = (
    "give_way",
    "close_call",
    "following",
    "cooperative_reverse",
    "gap_alignment",
    "stopping",
    "cooperative_rotating",
    "oscillation",
)

DT = 0.1  # s, the control period; used only when a trajectory has a single frame
EPS = 1e-6  # s, slack when comparing durations made of float frame times

MOVE_SPEED = 0.05  # m/s (and rad/s for "stopped"): the rules' standing-still speed
SUSTAIN = 0.2  # s: two frames, so a single noisy velocity sample is not a motion
INTERACTION_RANGE = 3.5  # m between centres: side-by-side starts are up to 3 m apart and the
# rules' front region reaches 2.7 m; farther, the other robot is not what a robot reacts to
AHEAD_CONE = math.radians(45.0)  # in front, not beside (side by side is ~90 degrees off)
YIELD_STOP = 0.5  # s: the rules' back-off unit; shorter stops are forward/reverse switches
CLOSE_CALL_RANGE = 1.5  # m between centres: side by side 0.72 m apart, nose to tail 0.1 m
CLOSE_CALL_MAX = 2.0  # s: a brief evasive reverse; a longer one is a deliberate retreat
FOLLOW_WINDOW = 5.0  # s: 2-4 m at 0.4-0.75 m/s, the spacing of a trailing robot; longer, it
# waited and went on its own
CO_REVERSE_OVERLAP = 0.5  # s: longer than a chance coincidence of two brief reverses
ALIGN_RANGE = 1.5  # m from the gap centre: the nose is then within ~0.65 m of the wall
ALIGN_TURN = math.radians(30.0)  # more than steering noise or a gentle approach curve
STOP_MIN = 2.0  # s: longer than the rules' 0.5 s back-off cycles, so a real wait
ROTATE_TURN = math.radians(30.0)  # the same "deliberate turn" as gap alignment
ROTATE_WINDOW = 3.0  # s: >= 10 degrees/s, a turn rather than a slow drift
AIM_MIN_DISTANCE = 1.0  # m: nearer the gap, the bearing to its centre swings wildly
HOLD_DISTANCE = CLOSE_CALL_RANGE  # m: "a cautious distance" = never a close-call distance
OSC_ALTERNATIONS = 3  # forward-reverse-forward-reverse; two is one back-off and resume
OSC_WINDOW = 5.0  # s: dithering in place, not separate manoeuvres


@dataclass(frozen=True)
class Behaviour:
    """One detected behaviour: who showed it, over which seconds, and with whom."""

    name: str  # one of BEHAVIOURS
    robot: int  # the robot showing it (give-way: the yielder; pair rules: the follower)
    start: float  # s
    end: float  # s
    other: int | None = None  # the other robot involved (e.g. the leader)

    def __post_init__(self) -> None:
        if self.name not in BEHAVIOURS:
            raise ValueError(f"unknown behaviour {self.name!r}; known: {list(BEHAVIOURS)}")


@dataclass(frozen=True)
class _Track:
    """A trajectory in the form the rules read: per-robot columns [T, R]."""

    time: np.ndarray
    dt: float
    x: np.ndarray
    y: np.ndarray
    yaw: np.ndarray  # unwrapped over time
    v: np.ndarray
    w: np.ndarray
    active: np.ndarray  # not parked at the goal
    passed: tuple[int | None, ...]  # frame each robot first passes the gap
    gap_y: float

    @property
    def robots(self) -> int:
        return self.x.shape[1]

    @property
    def frames(self) -> int:
        return self.x.shape[0]

    def span(self, a: int, b: int) -> tuple[float, float]:
        """Start and end (s) of frames [a, b): a frame stands for the dt that follows it."""
        return float(self.time[a]), float(self.time[b - 1] + self.dt)


def _track(traj: Trajectory, gap_offset: float) -> _Track:
    for key in ("time", "pose", "velocity", "reached"):
        if key not in traj:
            raise ValueError(f"trajectory has no {key!r}; keys: {sorted(traj)}")
    time = np.asarray(traj["time"], dtype=np.float64).reshape(-1)
    pose = np.asarray(traj["pose"], dtype=np.float64)
    vel = np.asarray(traj["velocity"], dtype=np.float64)
    reached = np.asarray(traj["reached"], dtype=bool)
    t = time.shape[0]
    if pose.ndim != 3 or pose.shape[0] != t or pose.shape[2] != 3:
        raise ValueError(f"pose must be [T={t}, R, 3], got {pose.shape}")
    r = pose.shape[1]
    if vel.shape != (t, r, 2) or reached.shape != (t, r):
        raise ValueError(
            f"velocity must be [{t}, {r}, 2] and reached [{t}, {r}], got {vel.shape}, "
            f"{reached.shape}"
        )
    dt = float(np.median(np.diff(time))) if t > 1 else DT
    if not dt > 0:
        raise ValueError(f"time must increase, got a median step of {dt}")
    passed = []
    for i in range(r):
        idx = np.flatnonzero(pose[:, i, 0] > 0.0)
        passed.append(int(idx[0]) if idx.size else None)
    return _Track(
        time=time,
        dt=dt,
        x=pose[..., 0],
        y=pose[..., 1],
        yaw=np.unwrap(pose[..., 2], axis=0),
        v=vel[..., 0],
        w=vel[..., 1],
        active=~reached,
        passed=tuple(passed),
        gap_y=float(gap_offset),
    )


def _runs(mask: np.ndarray) -> list[tuple[int, int]]:
    """Maximal runs of True as [start, stop) frame indices."""
    m = np.concatenate([[False], np.asarray(mask, dtype=bool), [False]])
    edges = np.flatnonzero(m[1:] != m[:-1])
    return list(zip(edges[::2].tolist(), edges[1::2].tolist(), strict=True))


def _sustained(mask: np.ndarray, dt: float, seconds: float) -> np.ndarray:
    """`mask` with only its runs lasting >= `seconds` kept."""
    out = np.zeros_like(mask, dtype=bool)
    for a, b in _runs(mask):
        if (b - a) * dt >= seconds - EPS:
            out[a:b] = True
    return out


def _reversing(tr: _Track, i: int) -> np.ndarray:
    return _sustained((tr.v[:, i] < -MOVE_SPEED) & tr.active[:, i], tr.dt, SUSTAIN)


def _forward(tr: _Track, i: int) -> np.ndarray:
    return _sustained((tr.v[:, i] > MOVE_SPEED) & tr.active[:, i], tr.dt, SUSTAIN)


def _stopped(tr: _Track, i: int) -> np.ndarray:
    """Standing still, parked or not (callers add `active` where the robot must act)."""
    return (np.abs(tr.v[:, i]) < MOVE_SPEED) & (np.abs(tr.w[:, i]) < MOVE_SPEED)


def _distance(tr: _Track, i: int, j: int) -> np.ndarray:
    return np.hypot(tr.x[:, j] - tr.x[:, i], tr.y[:, j] - tr.y[:, i])


def _ahead(tr: _Track, i: int, j: int) -> np.ndarray:
    """Robot j ahead of robot i, in i's frame, per frame."""
    dx, dy = tr.x[:, j] - tr.x[:, i], tr.y[:, j] - tr.y[:, i]
    c, s = np.cos(tr.yaw[:, i]), np.sin(tr.yaw[:, i])
    fwd, side = c * dx + s * dy, -s * dx + c * dy
    return (fwd > 0) & (np.abs(side) <= fwd * math.tan(AHEAD_CONE))


def _pairs(tr: _Track) -> list[tuple[int, int]]:
    return [(i, j) for i in range(tr.robots) for j in range(tr.robots) if i != j]


def _follows(tr: _Track, i: int, j: int) -> bool:
    """Robot i passes the gap within FOLLOW_WINDOW after j, trailing it (j ahead)."""
    pi, pj = tr.passed[i], tr.passed[j]
    if pi is None or pj is None:
        return False
    lag = tr.time[pi] - tr.time[pj]
    return bool(0 < lag <= FOLLOW_WINDOW + EPS and _ahead(tr, i, j)[pj])


def _give_way(tr: _Track) -> list[Behaviour]:
    out = []
    for i, j in _pairs(tr):
        pi, pj = tr.passed[i], tr.passed[j]
        if pj is None or (pi is not None and pi <= pj):
            continue
        stop = _sustained(_stopped(tr, i) & tr.active[:, i], tr.dt, YIELD_STOP)
        yielding = (_reversing(tr, i) | stop) & (_distance(tr, i, j) <= INTERACTION_RANGE)
        idx = np.flatnonzero(yielding[:pj])  # both still before the gap
        if idx.size:
            out.append(Behaviour("give_way", i, float(tr.time[idx[0]]), float(tr.time[pj]), j))
    return out


def _close_call(tr: _Track) -> list[Behaviour]:
    out = []
    for i, j in _pairs(tr):
        near = _distance(tr, i, j) <= CLOSE_CALL_RANGE
        for a, b in _runs(_reversing(tr, i)):
            if (b - a) * tr.dt < CLOSE_CALL_MAX - EPS and near[a:b].any():
                out.append(Behaviour("close_call", i, *tr.span(a, b), j))
    return out


def _following(tr: _Track) -> list[Behaviour]:
    out = []
    for i, j in _pairs(tr):
        if _follows(tr, i, j):
            pi, pj = tr.passed[i], tr.passed[j]
            out.append(Behaviour("following", i, float(tr.time[pj]), float(tr.time[pi]), j))
    return out


def _cooperative_reverse(tr: _Track) -> list[Behaviour]:
    out = []
    for i, j in _pairs(tr):
        both = _reversing(tr, i) & _reversing(tr, j) & _ahead(tr, i, j)
        both &= _distance(tr, i, j) <= INTERACTION_RANGE
        for a, b in _runs(both):
            if (b - a) * tr.dt >= CO_REVERSE_OVERLAP - EPS:
                out.append(Behaviour("cooperative_reverse", i, *tr.span(a, b), j))
    return out


def _gap_alignment(tr: _Track) -> list[Behaviour]:
    out = []
    frame = np.arange(tr.frames)
    for i in range(tr.robots):
        passed = tr.passed[i]
        before = frame < (tr.frames if passed is None else passed)
        near = np.hypot(tr.x[:, i], tr.y[:, i] - tr.gap_y) <= ALIGN_RANGE
        for a, b in _runs(near & before & tr.active[:, i]):
            yaw = tr.yaw[a:b, i]
            lo, hi = int(np.argmin(yaw)), int(np.argmax(yaw))
            if yaw[hi] - yaw[lo] > ALIGN_TURN:
                k0, k1 = sorted((lo, hi))
                start, end = float(tr.time[a + k0]), float(tr.time[a + k1])
                out.append(Behaviour("gap_alignment", i, start, end))
    return out


def _stopping(tr: _Track) -> list[Behaviour]:
    out = []
    for i, j in _pairs(tr):
        waiting = _stopped(tr, i) & tr.active[:, i]
        standing = _stopped(tr, j) | ~tr.active[:, j]  # a parked robot stands too
        wait = waiting & standing & _ahead(tr, i, j) & (_distance(tr, i, j) <= INTERACTION_RANGE)
        for a, b in _runs(wait):
            if (b - a) * tr.dt > STOP_MIN + EPS:
                out.append(Behaviour("stopping", i, *tr.span(a, b), j))
    return out


def _cooperative_rotating(tr: _Track) -> list[Behaviour]:
    out = []
    window = max(1, round(ROTATE_WINDOW / tr.dt))
    for i, j in _pairs(tr):
        if not _follows(tr, i, j):
            continue
        pi, pj = tr.passed[i], tr.passed[j]
        assert pi is not None and pj is not None  # _follows checked both
        dx, dy = -tr.x[:pj, j], tr.gap_y - tr.y[:pj, j]
        err = np.abs(np.angle(np.exp(1j * (np.arctan2(dy, dx) - tr.yaw[:pj, j]))))
        err = np.where(np.hypot(dx, dy) > AIM_MIN_DISTANCE, err, np.nan)
        later = np.where(np.isnan(err), np.inf, err)  # an undefined error never ends a turn
        dist, rev = _distance(tr, i, j), _reversing(tr, i)
        for t1 in range(pj - 1):
            seg = later[t1 + 1 : min(t1 + window, pj - 1) + 1]
            if np.isnan(err[t1]) or not err[t1] - seg.min() > ROTATE_TURN:
                continue
            if dist[t1 : pj + 1].min() > HOLD_DISTANCE and not rev[t1 : pj + 1].any():
                start, end = float(tr.time[t1]), float(tr.time[pi])
                out.append(Behaviour("cooperative_rotating", i, start, end, j))
                break
    return out


def _oscillation(tr: _Track) -> list[Behaviour]:
    out = []
    n = OSC_ALTERNATIONS
    for i in range(tr.robots):
        moves = sorted(
            [(a, 1) for a, _ in _runs(_forward(tr, i))]
            + [(a, -1) for a, _ in _runs(_reversing(tr, i))]
        )
        alt = [a for (a, s), (_, s0) in zip(moves[1:], moves[:-1], strict=True) if s != s0]
        spans: list[list[float]] = []
        for k in range(len(alt) - n + 1):
            t0, t1 = float(tr.time[alt[k]]), float(tr.time[alt[k + n - 1]])
            if t1 - t0 > OSC_WINDOW + EPS:
                continue
            if spans and t0 <= spans[-1][1]:
                spans[-1][1] = t1
            else:
                spans.append([t0, t1])
        out += [Behaviour("oscillation", i, t0, t1) for t0, t1 in spans]
    return out


DETECTORS: dict[str, Callable[[_Track], list[Behaviour]]] = {
    "give_way": _give_way,
    "close_call": _close_call,
    "following": _following,
    "cooperative_reverse": _cooperative_reverse,
    "gap_alignment": _gap_alignment,
    "stopping": _stopping,
    "cooperative_rotating": _cooperative_rotating,
    "oscillation": _oscillation,
}
assert tuple(DETECTORS) == BEHAVIOURS


def detect(traj: Trajectory, gap_offset: float = 0.0) -> list[Behaviour]:
    """Every behaviour each rule finds in `traj`, by start time."""
    tr = _track(traj, gap_offset)
    if tr.frames == 0:
        return []
    found = [b for rule in DETECTORS.values() for b in rule(tr)]
    return sorted(found, key=lambda b: (b.start, BEHAVIOURS.index(b.name), b.robot))


def frequencies(
    trajs: Sequence[Trajectory], gap_offsets: Sequence[float] | None = None
) -> dict[str, float]:
    """% of `trajs` showing each behaviour at least once (every name of BEHAVIOURS)."""
    if not trajs:
        raise ValueError("frequencies needs at least one trajectory")
    offsets = [0.0] * len(trajs) if gap_offsets is None else list(gap_offsets)
    if len(offsets) != len(trajs):
        raise ValueError(f"{len(offsets)} gap offsets for {len(trajs)} trajectories")
    counts = dict.fromkeys(BEHAVIOURS, 0)
    for traj, off in zip(trajs, offsets, strict=True):
        for name in {b.name for b in detect(traj, off)}:
            counts[name] += 1
    return {name: 100.0 * c / len(trajs) for name, c in counts.items()}
