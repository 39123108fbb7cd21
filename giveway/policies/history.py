"""A short history of maps for the learned networks (`model.map_history`).

A memoryless policy reacts to every cell that drops out of one map (the `noisy` profile
drops 15 % of them each step); the last N maps together still hold it. In training the
window is TorchRL's `CatFrames` on the env (so the collected batch, and with it the PPO
loss and the critic, see the stacked maps); in evaluation the policy keeps the same window
itself (`WindowedPolicy`), so every evaluated env and harness stays as it is.

Both give ``("agents", "observation", "occupancy")`` as [..., R, N, 80, 80], oldest first,
and fill a slot's window with its first map when its episode starts (CatFrames' "same"
padding).
"""

from __future__ import annotations

from collections.abc import Mapping

import torch
from tensordict import TensorDictBase
from tensordict.nn import TensorDictModuleBase
from torchrl.envs import CatFrames, Compose, UnsqueezeTransform

OCCUPANCY = ("agents", "observation", "occupancy")


def _check_frames(frames: int) -> None:
    if frames < 2:
        raise ValueError(f"a map history needs at least 2 frames, got {frames}")


def map_history_transform(frames: int) -> Compose:
    """Env transforms giving the last `frames` maps: [..., 80, 80] -> [..., frames, 80, 80]."""
    _check_frames(frames)
    return Compose(
        UnsqueezeTransform(dim=-3, in_keys=[OCCUPANCY], out_keys=[OCCUPANCY]),
        # the env resets whole slots: the root "_reset" / "done" (the "agents" ones follow)
        CatFrames(
            N=frames,
            dim=-3,
            in_keys=[OCCUPANCY],
            padding="same",
            reset_key="_reset",
            done_key="done",
        ),
    )


class WindowedPolicy(TensorDictModuleBase):
    """`policy` (trained on `map_history_transform`'s window) for envs that give one map: it
    keeps the window itself and hands `policy` a shallow copy holding it, so the env's own
    entries keep their shapes. A slot whose ``("info", "time")`` is 0 has just started an
    episode (evaluation envs carry the privileged ``info``): its window restarts from that
    map."""

    def __init__(self, policy: TensorDictModuleBase, frames: int) -> None:
        super().__init__()
        _check_frames(frames)
        self.policy, self.frames = policy, frames
        self.in_keys = [*policy.in_keys, ("info", "time")]
        self.out_keys = list(policy.out_keys)
        self.window: torch.Tensor | None = None

    def forward(self, td: TensorDictBase) -> TensorDictBase:
        fresh = episode_starts(td, "a policy with a map history")
        occ = td.get(OCCUPANCY).unsqueeze(-3)  # [E, R, 1, M, M]
        if self.window is None or self.window.shape[:2] != occ.shape[:2]:
            self.window = occ.repeat_interleave(self.frames, dim=-3)
        else:
            self.window = torch.cat([self.window[:, :, 1:], occ], dim=-3)
            self.window[fresh] = occ[fresh]  # broadcast over the window
        return act_on_maps(self.policy, td, self.window)


def episode_starts(td: TensorDictBase, who: str) -> torch.Tensor:
    """[E] True where a slot's episode just began (its ``("info", "time")`` is 0): what a
    policy keeping per-episode state of its own (a window, a fused map) restarts on."""
    if ("info", "time") not in td.keys(include_nested=True):
        raise KeyError(
            f"{who} reads ('info', 'time') to see episodes start, which this tensordict "
            "lacks (a GiveWayEnv gives it, privileged_info or not)"
        )
    return td.get(("info", "time")).reshape(-1) <= 1e-6


def act_on_maps(
    policy: TensorDictModuleBase, td: TensorDictBase, occupancy: torch.Tensor
) -> TensorDictBase:
    """`policy`'s actions for `td` as if its maps were `occupancy`: it acts on a shallow
    copy, so the env's own entries keep their values and shapes."""
    view = td.copy()
    view.set(OCCUPANCY, occupancy)
    view = policy(view)
    for key in policy.out_keys:
        td.set(key, view.get(key))
    return td


def widen_history(
    state: Mapping[str, torch.Tensor], like: Mapping[str, torch.Tensor], frames: int
) -> dict[str, torch.Tensor]:
    """A one-map network's weights (`state`) for the `frames`-map network `like`: each first
    layer's newest-map weights are the old ones and the older maps' are zero, so the widened
    network acts exactly as the old one until training gives the older maps a say (`resume`
    of a one-map checkpoint with `model.map_history=N`). Patch layout: [out, frames * 64],
    newest last; convolution: [out, frames, 5, 5]."""
    _check_frames(frames)
    out = dict(state)
    for name, new in like.items():
        old = state.get(name)
        if old is None or old.shape == new.shape:
            continue
        if new.dim() not in (2, 4) or new.shape[1] != frames * old.shape[1]:
            raise ValueError(
                f"{name}: {tuple(old.shape)} cannot widen to {tuple(new.shape)} ({frames} maps)"
            )
        wide = torch.zeros_like(new)
        if new.dim() == 2:  # a patch embedding
            wide.view(new.shape[0], frames, old.shape[1])[:, -1] = old
        else:  # a convolution's input channels
            wide[:, -old.shape[1] :] = old
        out[name] = wide
    return out
