# The straight tunnel of SPEC section 1: side walls along x, a wall across at x = 0 with one
# opening of gap_width centred at gap_offset.
defaults:
  - noise: train
  - _self_

layout: tunnel
num_envs: 16
num_robots: 2
tunnel_width: 4.5
road_width: 3.0
wall_thickness: 0.3
gap_width: 0.85
gap_offset: 0.0
gap_offset_spread: 0.0   # per episode: the gap centre moves by uniform +-this (training robustness)
layout_mix: []           # per episode: the layout drawn from this list, e.g. [tunnel,road] (training robustness)
corridor_width_spread: 0.0  # per episode: tunnel_width / road_width uniform +-this (training robustness)
wall_thickness_spread: 0.0  # per episode: the gap wall's thickness uniform +-this, >= 0.05 m (training robustness)
wall_thickness_draw: both  # both: +-spread; thicker: only + (never thinner than wall_thickness)
start_distance: 4.0
start_distance_spread: 0.0  # per episode: start distance uniform +-this (training robustness)
start_separation: [1.0, 3.0]
heading_noise: 0.0
start_wall_fraction: 0.0  # per episode: the starts pushed against a side wall with this probability
goal_distance: 4.0
goal_distance_spread: 0.0   # per episode: goal distance uniform +-this (training robustness)
randomised_fraction: 1.0  # the share of episodes drawn with the randomisation above (else nominal)
randomised_gap_width: []  # [low, high]: randomised episodes draw the gap width in [max(low, gap), high]
goal_radius: 0.5
goal_min_separation: 1.5
corridor_margin: 3.0
end_walls: fixed          # fixed (behind the farthest start a spread allows) | follow (each episode's)
episode_seconds: 40.0
control_hz: 10.0
physics_substeps: 2
friction: 0.1
privileged_info: true
raster_resolution: 0.025   # m: the world bitmap maps are read from (edges snap to it; README, "Choices where the SPEC is silent")
prior_priority: random     # the bootstrap prior's give-way rule: random (SPEC) | right_first
prior_weight_obs: false    # output ("agents", "prior_weight"); training sets it from model.critic_prior_weight
