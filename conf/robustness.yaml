# python experiments/robustness.py [methods=[mappo,brw,rr]] [trials=50] [checkpoint=PATH]
#     [only=[nominal,road]] ['+variations.NAME={field:value}'] [out=results/robustness]
# Held-out variations of layout, geometry and starts (each a set of env.* overrides on the
# nominal task, sensors noise-free), every method through the one evaluation:
# <out>.json (rows per variation and method), <out>.md (the matrix) and <out>.png (heatmap).
defaults:
  - env: tunnel
  - _self_
  - override env/noise: none

methods: [mappo, brw, rr]
checkpoint: checkpoints/giveway_mappo.pt
gaps: [1.5, 0.85]
trials: 50             # per gap and variation
seed: 1                # not the benchmark's seed 0: other starts than Table I's
num_envs: 25
variations:            # name: env overrides; values outside what the training drew test generalisation
  nominal: {}
  gap_offset_+0.25: {gap_offset: 0.25}
  gap_offset_-0.5: {gap_offset: -0.5}
  gap_offset_+0.9: {gap_offset: 0.9}
  heading_noise_0.3: {heading_noise: 0.3}
  start_distance_3: {start_distance: 3.0}
  start_distance_6: {start_distance: 6.0}
  start_separation_1.0-1.4: {start_separation: [1.0, 1.4]}
  goal_distance_3: {goal_distance: 3.0}
  tunnel_width_4.0: {tunnel_width: 4.0}
  tunnel_width_5.5: {tunnel_width: 5.5}
  wall_thickness_0.6: {wall_thickness: 0.6}
  road: {layout: road}
  road_gap_offset_+0.3: {layout: road, gap_offset: 0.3}
  three_robots: {num_robots: 3, tunnel_width: 6.0}
only: []               # run these variations only (empty: all); add one with +variations.NAME={...}
out: results/robustness
merge: false           # re-measure these methods only: keep the other methods' rows in <out>.json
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
