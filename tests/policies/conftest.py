"""Shared by the policy tests."""

import pytest
import torch


class Spy(torch.nn.Module):
    """Records the occupancy it is given and drives straight ahead."""

    def __init__(self) -> None:
        super().__init__()
        self.seen: list[torch.Tensor] = []

    def forward(self, occ: torch.Tensor) -> torch.Tensor:
        self.seen.append(occ.clone())
        return torch.tensor([0.75, 0.3]).expand(*occ.shape[:2], 2).clone()


@pytest.fixture
def spy() -> type[Spy]:
    """A network stand-in that records the maps it is given (make one per policy)."""
    return Spy
