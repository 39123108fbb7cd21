# Root config. Groups: env (tunnel | road), env/noise (train | none | noisy).
# Training, evaluation and their groups (model, algo, curriculum, policy, ...) build on this.
defaults:
  - env: tunnel
  - _self_

seed: 0

reward:
  delay: 1.0            # per second while a robot is still driving
  collision_scale: 0.3  # extra delay fraction on each step touching an obstacle
  goal: 1000.0          # once, on arrival

rollout:
  episodes: 4
  out: outputs/rollout.png

hydra:
  output_subdir: null
  run:
    dir: .
  job:
    chdir: false
