# python experiments/evaluate.py policy=<name> [eval.gaps=[1.5,1.0,0.85]] [eval.trials=100]
#     [eval.out=results/<file>.json] [env.* overrides] [env/noise=noisy] [env=road]
# Groups: policy (mappo | prior | gap_follow | brw | rr | hybrid_astar | orca), env (tunnel |
# road), env/noise (none, the default here | train | noisy). Checked against
# giveway.config.EvaluateConfig at start-up.
defaults:
  - env: tunnel
  - policy: mappo
  - _self_
  - override env/noise: none

eval:
  gaps: [1.5, 1.0, 0.85]
  trials: 100         # per gap
  seed: 0             # trial k of slot e draws from (seed, e): all methods meet the same starts
  num_envs: 20        # trials stepped together (slots of batched envs)
  workers: 1          # >1: slots spread over processes (TorchRL ParallelEnv), same trials
  out: null           # JSON results file (schema in the README)
  progress: true
  torch_threads: 1    # the env bounds evaluation; a second thread fights it for a core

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
