"""The MA_bootstrap and gap curricula: collector hooks with saved state (SPEC section 5)."""

from giveway.curricula.bootstrap import BootstrapHook
from giveway.curricula.curriculum import Curriculum, make_curriculum
from giveway.curricula.episodes import Episode, finished_episodes
from giveway.curricula.gap import GapHook, gap_schedule
from giveway.curricula.hooks import Hook
from giveway.curricula.slots import Slots

__all__ = [
    "BootstrapHook",
    "Curriculum",
    "Episode",
    "GapHook",
    "Hook",
    "Slots",
    "finished_episodes",
    "gap_schedule",
    "make_curriculum",
]
