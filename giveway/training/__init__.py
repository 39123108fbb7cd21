"""MAPPO assembled from TorchRL parts, the loop that calls the hooks, logging, checkpoints."""
