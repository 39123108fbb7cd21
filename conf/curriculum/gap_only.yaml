# Gap curriculum from 2.0 m, no prior.
defaults:
  - bootstrap_gap
  - _self_
name: gap_only
bootstrap:
  enabled: false
