# SLURM cluster: python experiments/train.py -m hydra/launcher=slurm curriculum=... seed=0,...,29
defaults:
  - submitit_slurm
  - _self_
timeout_min: 240
cpus_per_task: 2
mem_gb: 8
nodes: 1
tasks_per_node: 1
submitit_folder: ${hydra.sweep.dir}/.submitit/%j
