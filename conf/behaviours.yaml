# python experiments/behaviours.py policy=<name> [policy.checkpoint=PATH] scenario=A|B|C|D|all
#     [stats.enabled=true stats.policies=[mappo,brw,rr] stats.trials=100]
# A scenario's top-down plot (time-coloured trajectories, detected behaviours marked) and
# GIF go to out_dir/<policy>_<scenario>.{png,gif}; scenario=all runs A-D and writes
# out_dir/index.md. With stats.enabled, the frequency of each behaviour per policy over
# stats.trials evaluation trials at stats.gap and over the four scenarios:
# out_dir/frequencies.{json,md}.
defaults:
  - env: tunnel
  - policy: mappo
  - scenario: A
  - _self_
  - override env/noise: none

seed: 0
out_dir: results/behaviours
gif: true
stats:
  enabled: false
  policies: [mappo, brw, rr]
  trials: 100
  gap: 0.85

reward:
  delay: 1.0
  collision_scale: 0.3
  goal: 1000.0

hydra:
  output_subdir: null
  job:
    chdir: false
  run:
    dir: .
  sweep:
    dir: multirun
    subdir: .
