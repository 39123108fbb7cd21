import pytest
import torch

from giveway.env import GiveWayEnv
from giveway.evaluation.rollouts import run_episodes


def test_counts_each_slots_share_and_is_reproducible():
    def run():
        env = GiveWayEnv(num_envs=4, num_robots=2, seed=3, episode_seconds=1.0)
        env.set_slot_params(bootstrap_weight=1.0)
        zero = lambda td: td.set(("agents", "action"), torch.zeros(4, 2, 2))  # noqa: E731
        out = run_episodes(env, zero, 6)
        env.close()
        return out

    a, b = run(), run()
    assert a.episodes == 8  # ceil(6 / 4) = 2 per slot
    assert a.timeouts == 8 and a.success == 0.0  # 1 s is too short to arrive
    assert a == b
    with pytest.raises(ValueError, match="episodes"):
        run_episodes(GiveWayEnv(num_envs=1), lambda td: td, 0)
