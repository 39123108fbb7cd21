# Stand-in for the paper's Gazebo / field tests (Table II).
name: noisy
dropout: 0.15
false_positive: 0.005
pose_std: [0.03, 0.02]     # map jitter: metres, radians
action_scale: [0.85, 1.0]  # track slip, drawn per robot per episode
latency_steps: 1
episode_fraction: 1.0  # each episode noisy with this probability, else noise-free
on_randomised: true  # false: episodes drawn with env randomisation are noise-free
