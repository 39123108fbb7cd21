# No curriculum: the gap fixed at the target, no prior.
defaults:
  - bootstrap_gap
  - _self_
name: end_to_end
bootstrap:
  enabled: false
gap:
  enabled: false
