seed: 0
run_dir: /tmp/runs/s53_r02
resume: /tmp/runs/s53_r02_src.pt
resume_curriculum: true
checkpoint_every: 10
keep_milestones: true
keep_best: true
progress: false
max_minutes: 965.0
env:
  layout: tunnel
  num_envs: 64
  num_robots: 2
  tunnel_width: 4.5
  road_width: 3.0
  wall_thickness: 0.3
  gap_width: 0.85
  gap_offset: 0.0
  gap_offset_spread: 0.6
  layout_mix: []
  corridor_width_spread: 0.75
  wall_thickness_spread: 0.2
  wall_thickness_draw: both
  start_distance: 4.0
  start_distance_spread: 1.5
  start_separation:
  - 1.0
  - 3.0
  heading_noise: 0.15
  start_wall_fraction: 0.2
  goal_distance: 4.0
  goal_distance_spread: 1.0
  randomised_fraction: 0.2
  randomised_gap_width:
  - 0.85
  - 1.0
  goal_radius: 0.5
  goal_min_separation: 1.5
  corridor_margin: 3.0
  end_walls: follow
  episode_seconds: 40.0
  control_hz: 10.0
  physics_substeps: 2
  friction: 0.1
  privileged_info: true
  raster_resolution: 0.025
  prior_priority: right_first
  prior_weight_obs: true
  noise:
    name: noisy
    dropout: 0.15
    false_positive: 0.005
    pose_std:
    - 0.03
    - 0.02
    action_scale:
    - 0.85
    - 1.0
    latency_steps: 1
    episode_fraction: 1.0
    on_randomised: true
reward:
  delay: 1.0
  collision_scale: 300.0
  goal: 1000.0
  progress: 0.0
  robot_collision: 0.0
model:
  encoder: patch
  map_features: 64
  patch_channels: 32
  encoder_dtype: float32
  hidden:
  - 256
  - 256
  init_scale: 0.3
  tanh_loc: true
  distribution: tanh_normal
  critic_prior_weight: true
  goal_polar: true
  map_history: 1
  map_fusion:
    enabled: true
    alpha: 0.2
    threshold: 0.5
    soft: true
    latency_steps: null
algo:
  frames_per_batch: 4096
  total_frames: 60000000
  epochs: 2
  minibatch_size: 2048
  lr: 5.0e-05
  gamma: 0.995
  lmbda: 0.98
  clip_epsilon: 0.2
  entropy_coeff: 0.005
  entropy_coeff_at_target: 0.005
  entropy_coeff_stalled: 0.02
  stall_timeout: 50.0
  stall_batches: 5
  lr_at_target: null
  lr_at_target_after: 0
  critic_coeff: 1.0
  max_grad_norm: 1.0
  target_kl: 0.05
  lr_schedule: constant
  desired_kl: 0.01
  lr_min: 1.0e-05
  lr_max: 0.001
  reward_scale: 0.001
  value_norm: false
  normalize_advantage: true
  actor_ema: 0.99
  team_reward: true
  aux_gap_coeff: 0.3
  collector: single
  workers: 2
  torch_threads: 2
  reuse_freed_memory: true
curriculum:
  name: bootstrap_gap
  scope: global
  advance: window
  streak: 5
  window: 100
  window_rate: 0.8
  count_episodes: nominal
  bootstrap:
    enabled: true
    k0: 400.0
    k_min: 1.0
    decay: 0.75
  gap:
    enabled: true
    start: 2.0
    target: 0.85
    coarse_step: 0.1
    coarse_until: 1.0
    fine_step: 0.05
    skip_stale: false
  randomisation:
    enabled: false
    start: 0.0
    step: 0.1
    window_rate: null
    window_rate_down: null
  randomised_bootstrap:
    enabled: false
    k: 400.0
    layouts: []
    window_rate: null
logger:
  backend: csv
  project: giveway
  mode: offline
eval:
  every_batches: 10
  episodes: 32
  gap_width: 0.85
  num_envs: 16
  noisy: true
  live: false
