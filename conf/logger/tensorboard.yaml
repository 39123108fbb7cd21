backend: tensorboard
project: giveway
mode: offline
