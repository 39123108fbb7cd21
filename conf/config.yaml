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
resume: null            # path to a checkpoint.pt: continue that run; auto: run_dir's own, if any
                        # (a finished run then does nothing: restartable multirun sweeps)
resume_curriculum: true # false: keep the checkpoint's weights, start the curriculum as configured
checkpoint_every: 10    # batches
keep_milestones: true   # a resumable copy each time the slowest slot's k or gap steps: runs/.../milestones/
keep_best: true         # a resumable copy as runs/.../best.pt at each periodic evaluation that matches or beats the best
progress: true
max_minutes: null       # stop (with a checkpoint) after this much wall-clock time

env:                    # training's own values (evaluation composes env without these)
  num_envs: 64          # more slots: more PPO updates per curriculum step
  prior_priority: right_first  # the prior's yielder as a rule the robots can see (README)

reward:
  delay: 1.0            # per second while a robot is still driving
  # extra delay fraction on each step touching an obstacle. The SPEC's 0.3 leaves policies
  # that scrape the gap's edges; 300 (30 per step) is the deviation the SPEC allows, with
  # the 0.3 and 100 runs beside it in results/probes/README.md. Evaluation keeps 0.3
  collision_scale: 300.0
  goal: 1000.0          # once, on arrival
  progress: 0.0         # optional shaping (an ablation, not the SPEC's main result): per metre of path progress
  robot_collision: 0.0  # optional (an ablation, not the SPEC's main result): once, per driving robot, on a robot-robot collision

hydra:
  output_subdir: null   # no .hydra folders; the run writes its own config.yaml
  job:
    chdir: false        # relative paths on the command line mean what they say
  run:
    dir: .
  sweep:
    dir: multirun        # Hydra's multirun.yaml and submitit logs; runs go to run_dir
    subdir: .
