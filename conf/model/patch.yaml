# 8 x 8 patch embedding (10 x 10 x 32) to 64 map features, 256 x 256 MLP heads.
encoder: patch
map_features: 64
patch_channels: 32       # features per 8 x 8 patch (the encoder is most of an update's arithmetic)
encoder_dtype: float32   # float32 | bfloat16: the encoder under torch.autocast (the encoder ~2x, end to end 1.05-1.3x, on CPUs with native bf16: README)
hidden: [256, 256]
init_scale: 0.3
tanh_loc: true           # bound the TanhNormal's pre-squash mean
distribution: tanh_normal    # tanh_normal | normal (a Gaussian in action units, clipped by the env)
critic_prior_weight: true  # the critic also reads the slot's bootstrap weight k/k0
goal_polar: true         # the goal also as distance and bearing (cos, sin)
map_history: 1            # the last N maps (CatFrames), oldest first: cells dropped from one map are in another
map_fusion:               # the robot's own filter: maps aligned by odometry and averaged (noisy sensors)
  enabled: false
  alpha: 0.2              # weight of the newest map
  threshold: 0.5
  latency_steps: null     # compensated sensor delay; null: env.noise.latency_steps
  soft: false             # true: the networks see the average (float), not it thresholded
