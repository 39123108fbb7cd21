"""The hook interface the training loop calls (after BenchMARL's callbacks).

Every method is a no-op by default, so a hook implements only what it needs. The loop calls
`on_batch_collected` after every collected batch, before the update; `on_evaluation_end`
after each periodic evaluation; `on_train_end` once. `state_dict` / `load_state_dict` make a
hook's state part of every checkpoint; `log` returns the scalars logged each batch.
"""

from __future__ import annotations

from typing import Any

from tensordict import TensorDictBase


class Hook:
    def on_batch_collected(self, batch: TensorDictBase) -> None:  # noqa: B027
        """Read the episodes that finished in `batch`; update state and env parameters."""

    def on_evaluation_end(self, metrics: dict[str, float]) -> None:  # noqa: B027
        """See the periodic evaluation's results."""

    def on_train_end(self) -> None:  # noqa: B027
        """Training is over (finished, interrupted, or out of time)."""

    def state_dict(self) -> dict[str, Any]:
        return {}

    def load_state_dict(self, state: dict[str, Any]) -> None:  # noqa: B027
        pass

    def log(self) -> dict[str, float]:
        return {}
