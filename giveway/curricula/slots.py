"""Global view over the per-slot parameters of one or several env instances.

A single-process collector holds one batched env (one `slot_params` TensorDict); a
multi-process collector holds one per worker. Slot g is slot g % E of instance g // E, in
the order the collector concatenates its workers' batches.
"""

from __future__ import annotations

from collections.abc import Sequence

import numpy as np
import torch
from tensordict import TensorDictBase


class Slots:
    def __init__(self, params: Sequence[TensorDictBase]) -> None:
        self.params = list(params)
        self.per_instance = int(self.params[0].batch_size[0])
        self.size = self.per_instance * len(self.params)

    def set(self, name: str, values: np.ndarray | float, slots: np.ndarray | None = None) -> None:
        """Write `values` for `slots` (default all) into every instance's shared parameters."""
        idx = np.arange(self.size) if slots is None else np.asarray(slots, dtype=np.int64)
        vals = np.broadcast_to(np.asarray(values, dtype=np.float64), idx.shape)
        for inst, td in enumerate(self.params):
            mine = idx // self.per_instance == inst
            if mine.any():
                local = torch.as_tensor(idx[mine] % self.per_instance)
                td[name][local] = torch.as_tensor(vals[mine])

    def set_per_unit(self, name: str, values: np.ndarray, unit: int | None = None) -> None:
        """Write a curriculum's per-unit `values` (one per slot, or a single global one) to
        the slots of `unit`, or of every unit when `unit` is None."""
        values = np.asarray(values, dtype=np.float64)
        if unit is None:
            self.set(name, np.repeat(values, self.size // values.size))
        else:
            self.set(name, values[unit], None if values.size == 1 else np.array([unit]))

    def get(self, name: str) -> np.ndarray:
        return np.concatenate([td[name].numpy() for td in self.params])
