import numpy as np

from giveway.evaluation.harness import run_trials
from giveway.policies.base import ControllerPolicy, RobotView, footprint_points
from giveway.policies.hybrid_astar import HybridAStar, HybridAStarPlanner, cell_of

CELLS = (39.5 - np.arange(80)) * 0.1  # robot-frame x of each row, y of each column


def wall_map(x: float, opening: tuple[float, float] | None) -> np.ndarray:
    """An 80 x 80 map with a 0.3 m wall across it at robot-frame x, open over y in `opening`."""
    occ = np.zeros((80, 80), dtype=np.uint8)
    rows = np.abs(CELLS - x) <= 0.15
    closed = np.ones(80, dtype=bool)
    if opening is not None:
        closed = ~((CELLS >= opening[0]) & (CELLS <= opening[1]))
    occ[np.ix_(rows, closed)] = 1
    return occ


def hits(poses: np.ndarray, occ: np.ndarray) -> np.ndarray:
    """Independent check: which poses [P, 3] put the true 1.4 x 0.78 m footprint on a cell."""
    pts = footprint_points(poses, n=21)
    i, j = cell_of(pts[..., 0], pts[..., 1])
    inside = (i >= 0) & (i < 80) & (j >= 0) & (j < 80)
    return (occ[np.clip(i, 0, 79), np.clip(j, 0, 79)].astype(bool) & inside).any(-1)


def test_plans_through_the_opening_of_a_wall():
    occ = wall_map(2.0, (-0.25, 1.25))  # a 1.5 m opening centred 0.5 m to the left
    path = HybridAStarPlanner().plan(occ, (3.5, 0.5, 0.0), xy_tol=0.25, yaw_tol=0.35)
    assert path is not None
    assert np.hypot(*(path.poses[-1, :2] - (3.5, 0.5))) <= 0.25
    assert not hits(path.poses, occ).any()
    steps = np.hypot(*np.diff(path.poses[:, :2], axis=0).T)
    assert steps.max() <= 0.11  # densely sampled, so the check above covers the whole path
    at_wall = np.abs(path.poses[:, 0] - 2.0) <= 0.1
    assert at_wall.any()
    assert np.all(np.abs(path.poses[at_wall, 1] - 0.5) <= 0.75 - 0.39)


def test_replans_round_a_new_obstacle_or_stops():
    planner = HybridAStarPlanner()
    free = np.zeros((80, 80), dtype=np.uint8)
    first = planner.plan(free, (3.5, 0.0, 0.0), xy_tol=0.25, yaw_tol=0.35)
    assert first is not None and np.abs(first.poses[:, 1]).max() < 0.05  # straight ahead
    blocked = free.copy()  # a 0.6 x 0.6 m box on that path
    blocked[np.ix_(np.abs(CELLS - 2.0) <= 0.3, np.abs(CELLS) <= 0.3)] = 1
    assert hits(first.poses, blocked).any()
    second = planner.plan(blocked, (3.5, 0.0, 0.0), xy_tol=0.25, yaw_tol=0.35)
    assert second is not None and not hits(second.poses, blocked).any()
    assert np.abs(second.poses[:, 1]).max() > 0.6  # it goes round the box
    assert planner.plan(wall_map(2.0, None), (3.5, 0.0, 0.0), 0.25, 0.35) is None


def view_of(occ: np.ndarray, reached: bool = False) -> RobotView:
    """A robot at world (-2.5, 0) facing +x, goal 4 m past a 1.5 m gap at x = 0."""
    return RobotView(
        pose=np.array([[[-2.5, 0.0, 0.0]]]),
        velocity=np.zeros((1, 1, 2)),
        goal=np.array([[[4.0, 0.5]]]),
        reached=np.array([[reached]]),
        occupancy=occ[None, None],
        gap=np.array([[1.5, 0.0]]),
        time=np.zeros(1),
        dt=0.1,
    )


def test_controller_drives_keeps_a_valid_plan_and_stops_when_blocked():
    ctrl = HybridAStar(1, 1)
    occ = wall_map(2.5, (-0.75, 0.75))  # the gap wall, 2.5 m ahead
    a = ctrl.act(view_of(occ))
    assert a.shape == (1, 1, 2) and a[0, 0, 0] > 0.5 and abs(a[0, 0, 1]) <= 0.75
    assert ctrl.plans[0][0] is not None
    shut = wall_map(2.5, None)  # the gap blocked: no plan, and the old one collides
    assert np.all(ctrl.act(view_of(shut)) == 0.0) and ctrl.plans[0][0] is None
    assert np.all(ctrl.act(view_of(occ, reached=True)) == 0.0)


def test_single_robot_drives_through_a_15_gap_to_its_goal(quiet_env):
    env = quiet_env(num_envs=1, num_robots=1, gap_width=1.5, seed=0)
    (trial,) = run_trials(env, ControllerPolicy(HybridAStar(1, 1), seed=0), 1)
    assert trial.success
