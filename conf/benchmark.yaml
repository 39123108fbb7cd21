# python experiments/benchmark.py [methods=[brw,rr]] [checkpoint=PATH] [trials=100]
#     [hybrid_astar.trials=100 hybrid_astar.gaps=[1.5,1.0,0.85]] [noisy=false]
# Every method over the gaps, with the nominal (`none`) and the `noisy` sensor profiles:
# results/table1.json, results/table2.json (lists of evaluate.py's result objects, without
# the per-trial lists) and results/tables.md (ours beside the paper's).
defaults:
  - env: tunnel
  - _self_
  - override env/noise: none

methods: [prior, gap_follow, brw, rr, orca, hybrid_astar, mappo]
checkpoint: checkpoints/giveway_mappo.pt  # for mappo; skipped, with a note, if missing
gaps: [1.5, 1.0, 0.85]
trials: 100
seed: 0
num_envs: 20
noisy: true            # also the Table II analogue
hybrid_astar:          # the paper's default for the slow planner: 30 trials at 1.5 m
  trials: 30
  gaps: [1.5]
out_dir: results
summary_only: false   # only redraw out_dir/tables.md from the JSON files there
merge: false          # replace only these methods' rows in out_dir's JSON files (keep the others)
progress: true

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
