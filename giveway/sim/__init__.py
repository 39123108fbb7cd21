"""The physical world: geometry, PyBullet worlds, occupancy maps, noise. No TorchRL here."""
