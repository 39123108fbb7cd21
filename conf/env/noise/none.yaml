# Evaluation default: perfect maps and actuation.
name: none
dropout: 0.0
false_positive: 0.0
pose_std: [0.0, 0.0]
action_scale: [1.0, 1.0]
latency_steps: 0
