hydra:
  run:
    dir: .
  sweep:
    dir: .
    subdir: .
  launcher:
    _target_: hydra_plugins.hydra_joblib_launcher.joblib_launcher.JoblibLauncher
    n_jobs: 1
    backend: null
    prefer: processes
    require: null
    verbose: 0
    timeout: null
    pre_dispatch: 2*n_jobs
    batch_size: auto
    temp_folder: null
    max_nbytes: null
    mmap_mode: r
  sweeper:
    _target_: hydra._internal.core_plugins.basic_sweeper.BasicSweeper
    max_batch_size: null
    params: null
  help:
    app_name: ${hydra.job.name}
    header: '${hydra.help.app_name} is powered by Hydra.

      '
    footer: 'Powered by Hydra (https://hydra.cc)

      Use --hydra-help to view Hydra specific help

      '
    template: '${hydra.help.header}

      == Configuration groups ==

      Compose your configuration from those groups (group=option)


      $APP_CONFIG_GROUPS


      == Config ==

      Override anything in the config (foo.bar=value)


      $CONFIG


      ${hydra.help.footer}

      '
  hydra_help:
    template: 'Hydra (${hydra.runtime.version})

      See https://hydra.cc for more info.


      == Flags ==

      $FLAGS_HELP


      == Configuration groups ==

      Compose your configuration from those groups (For example, append hydra/job_logging=disabled
      to command line)


      $HYDRA_CONFIG_GROUPS


      Use ''--cfg hydra'' to Show the Hydra config.

      '
    hydra_help: ???
  hydra_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][HYDRA] %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
    root:
      level: INFO
      handlers:
      - console
    loggers:
      logging_example:
        level: DEBUG
    disable_existing_loggers: false
  job_logging:
    version: 1
    formatters:
      simple:
        format: '[%(asctime)s][%(name)s][%(levelname)s] - %(message)s'
    handlers:
      console:
        class: logging.StreamHandler
        formatter: simple
        stream: ext://sys.stdout
      file:
        class: logging.FileHandler
        formatter: simple
        filename: ${hydra.runtime.output_dir}/${hydra.job.name}.log
    root:
      level: INFO
      handlers:
      - console
      - file
    disable_existing_loggers: false
  env: {}
  mode: MULTIRUN
  searchpath: []
  callbacks: {}
  output_subdir: null
  overrides:
    hydra:
    - hydra/launcher=local
    - hydra.launcher.n_jobs=1
    - hydra.mode=MULTIRUN
    task:
    - env.num_envs=4
    - algo.frames_per_batch=64
    - algo.total_frames=256
    - algo.minibatch_size=64
    - eval.every_batches=2
    - eval.episodes=2
    - eval.num_envs=2
    - env.episode_seconds=3.0
    - checkpoint_every=1
    - progress=false
    - algo.torch_threads=1
    - algo.total_frames=128
    - curriculum=end_to_end,gap_only
    - seed=0,1
    - run_dir=/tmp/pytest-of-root/pytest-16/test_multirun_sweep_through_th0/${curriculum.name}/s${seed}
  job:
    name: train
    chdir: false
    override_dirname: algo.frames_per_batch=64,algo.minibatch_size=64,algo.torch_threads=1,algo.total_frames=128,algo.total_frames=256,checkpoint_every=1,curriculum=end_to_end,gap_only,env.episode_seconds=3.0,env.num_envs=4,eval.episodes=2,eval.every_batches=2,eval.num_envs=2,progress=false,run_dir=/tmp/pytest-of-root/pytest-16/test_multirun_sweep_through_th0/${curriculum.name}/s${seed},seed=0,1
    id: ???
    num: ???
    config_name: config
    env_set: {}
    env_copy: []
    config:
      override_dirname:
        kv_sep: '='
        item_sep: ','
        exclude_keys: []
  runtime:
    version: 1.3.8
    version_base: '1.3'
    cwd: /work/main
    config_sources:
    - path: hydra.conf
      schema: pkg
      provider: hydra
    - path: /work/main/conf
      schema: file
      provider: main
    - path: ''
      schema: structured
      provider: schema
    output_dir: ???
    choices:
      eval: periodic
      logger: csv
      curriculum: bootstrap_gap
      algo: mappo
      model: patch
      env: tunnel
      env/noise: train
      hydra/env: default
      hydra/callbacks: null
      hydra/job_logging: default
      hydra/hydra_logging: default
      hydra/hydra_help: default
      hydra/help: default
      hydra/sweeper: basic
      hydra/launcher: local
      hydra/output: default
  verbose: false
env:
  noise:
    name: train
    dropout: 0.05
    false_positive: 0.0
    pose_std:
    - 0.0
    - 0.0
    action_scale:
    - 1.0
    - 1.0
    latency_steps: 0
  layout: tunnel
  num_envs: 4
  num_robots: 2
  tunnel_width: 4.5
  road_width: 3.0
  wall_thickness: 0.3
  gap_width: 0.85
  gap_offset: 0.0
  start_distance: 4.0
  start_separation:
  - 1.0
  - 3.0
  heading_noise: 0.0
  goal_distance: 4.0
  goal_radius: 0.5
  goal_min_separation: 1.5
  corridor_margin: 3.0
  episode_seconds: 3.0
  control_hz: 10.0
  physics_substeps: 2
  friction: 0.1
  privileged_info: true
model:
  encoder: patch
  map_features: 64
  hidden:
  - 256
  - 256
  init_scale: 0.3
  tanh_loc: true
algo:
  frames_per_batch: 64
  total_frames: 128
  epochs: 2
  minibatch_size: 64
  lr: 0.0003
  gamma: 0.99
  lmbda: 0.95
  clip_epsilon: 0.2
  entropy_coeff: 0.001
  critic_coeff: 1.0
  max_grad_norm: 1.0
  target_kl: 0.05
  reward_scale: 0.001
  value_norm: false
  collector: single
  workers: 2
  torch_threads: 1
curriculum:
  name: bootstrap_gap
  scope: per_env
  advance: consecutive
  streak: 5
  window: 100
  window_rate: 0.8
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
logger:
  backend: csv
  project: giveway
  mode: offline
eval:
  every_batches: 2
  episodes: 2
  gap_width: 0.85
  num_envs: 2
seed: 0
run_dir: /tmp/pytest-of-root/pytest-16/test_multirun_sweep_through_th0/${curriculum.name}/s${seed}
resume: null
checkpoint_every: 1
progress: false
max_minutes: null
reward:
  delay: 1.0
  collision_scale: 0.3
  goal: 1000.0
