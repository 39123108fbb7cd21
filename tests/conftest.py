import os
import sys

import pytest
import torch

sys.path.insert(0, os.path.dirname(os.path.dirname(os.path.abspath(__file__))))

torch.set_num_threads(1)


@pytest.fixture
def quiet_env():
    """Factory for small noise-free envs, closed after the test."""
    from giveway.config import EnvConfig, NoiseConfig
    from giveway.env import GiveWayEnv

    made = []

    def make(**kw):
        kw.setdefault("num_envs", 1)
        cfg = EnvConfig(noise=NoiseConfig(name="none", dropout=0.0))
        env = GiveWayEnv(config=cfg, **kw)
        made.append(env)
        return env

    yield make
    for env in made:
        if env.world.connected:
            env.close()
