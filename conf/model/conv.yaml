# Three 5x5 stride-2 convolutions: the paper-like encoder, several times slower on CPU.
defaults:
  - patch
  - _self_
encoder: conv
patch_channels: null     # the conv stack has no patch width (a number here is an error)
distribution: tanh_normal    # tanh_normal | normal (a Gaussian in action units, clipped by the env)
critic_prior_weight: true  # the critic also reads the slot's bootstrap weight k/k0
