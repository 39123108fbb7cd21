# python experiments/train.py [group=option ...] [field=value ...]
# Groups: env (tunnel | road), env/noise (train | none | noisy), model, algo, curriculum
# (bootstrap_gap | gap_only | bootstrap_only | end_to_end), logger (csv | wandb),
# eval; hydra/launcher (local | slurm) for multirun sweeps. Checked against
# giveway.config.TrainConfig at start-up.
defaults:
  - env: tunnel
  - model: patch
  - algo: mappo
  - curriculum: bootstrap_gap
  - logger: csv
  - eval: periodic
  - _self_

seed: 0
run_dir: runs/${curriculum.name}/seed${seed}
resume: null            # path to a checkpoint.pt: continue that run
resume_curriculum: true # false: keep the checkpoint's weights, start the curriculum as configured
checkpoint_every: 10    # batches
keep_milestones: true   # a resumable copy each time the slowest slot's k or gap steps: runs/.../milestones/
progress: true
max_minutes: null       # stop (with a checkpoint) after this much wall-clock time

env:                    # training's own values (evaluation composes env without these)
  num_envs: 64          # more slots: more PPO updates per curriculum step
  prior_priority: right_first  # the prior's yielder as a rule the robots can see (README)

reward:
  delay: 1.0            # per second while a robot is still driving
  collision_scale: 0.3  # extra delay fraction on each step touching an obstacle
  goal: 1000.0          # once, on arrival
  progress: 0.0         # optional shaping (an ablation, not the SPEC's main result): per metre of path progress

hydra:
  output_subdir: null   # no .hydra folders; the run writes its own config.yaml
  job:
    chdir: false        # relative paths on the command line mean what they say
  run:
    dir: .
  sweep:
    dir: multirun        # Hydra's multirun.yaml and submitit logs; runs go to run_dir
    subdir: .
