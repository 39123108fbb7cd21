# Bootstrap with the gap fixed at the target (0.85 m).
defaults:
  - bootstrap_gap
  - _self_
name: bootstrap_only
gap:
  enabled: false
