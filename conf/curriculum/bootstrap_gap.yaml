# The paper's method: MA_bootstrap at 2.0 m, then the gap curriculum 2.0 -> 0.85 m.
name: bootstrap_gap
scope: global           # per_env (the SPEC's default) | global: one k and gap for all slots
advance: window         # window (rate over the last window) | consecutive (the paper: C reaches streak)
# global + window measured ahead of per_env + consecutive: README "Training status"
streak: 5
window: 100
window_rate: 0.8
count_episodes: all     # ours: nominal counts only the episodes env.randomised_fraction keeps nominal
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
  skip_stale: false     # ours: true ignores episodes drawn at the width just left (README, "Choices")
randomisation:          # ours, off: at the target gap, the share of env.*_spread / heading_noise /
  enabled: false        # layout_mix an episode draws rises start -> 1 by step on clean successes
  start: 0.0
  step: 0.1
  window_rate: null      # the window rule's rate here (null: window_rate above)
  window_rate_down: null # a full window at or below this rate steps back down (null: never)
randomised_bootstrap:   # ours, off: the prior mixed in again, in the randomised episodes of
  enabled: false        # `layouts` only, k decaying by the bootstrap's rule on those episodes
  k: 400.0              # the start, in bootstrap.k0's units
  layouts: []           # empty: every layout (e.g. [road])
  window_rate: null     # the window rule's rate here (null: window_rate above)
