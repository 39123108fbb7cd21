# Training default: "intermittent visibility", occupied cells drop out each step.
name: train
dropout: 0.05
false_positive: 0.0
pose_std: [0.0, 0.0]
action_scale: [1.0, 1.0]
latency_steps: 0
episode_fraction: 1.0  # each episode noisy with this probability, else noise-free
on_randomised: true  # false: episodes drawn with env randomisation are noise-free
