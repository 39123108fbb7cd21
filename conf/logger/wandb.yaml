# TorchRL WandbLogger, offline unless you set logger.mode=online.
backend: wandb
project: giveway
mode: offline
