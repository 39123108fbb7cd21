# TorchRL CSVLogger: one CSV per scalar under <run_dir>/logs/scalars/, readable without services.
backend: csv
project: giveway
mode: offline
