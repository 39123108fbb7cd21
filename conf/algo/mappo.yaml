frames_per_batch: 4096   # env-steps a batch (each has num_robots robot-steps)
total_frames: 5000000    # env-steps (the ablations' common budget)
epochs: 2
minibatch_size: 2048     # robot-steps a gradient step
lr: 1.0e-4
gamma: 0.995            # session 23, with the stall weight below (0.99 before)
lmbda: 0.98             # session 43 (0.95 before): 0.85 m with >= 95 % evaluation by 53.5 / 57.1 min on seeds 0 / 1
clip_epsilon: 0.2
entropy_coeff: 0.005
entropy_coeff_at_target: ${.entropy_coeff}  # the weight once every slot is at the target gap, stalled or not: by default entropy_coeff's, set so the stall rule is off there (null: entropy_coeff and the stall rule; 0.002 measured no gain)
entropy_coeff_stalled: 0.02    # ours: the entropy weight while the training episodes mostly time out, before the target (null: off; session 23: 0.85 m at 23-27 min on 3 seeds)
stall_timeout: 50.0            # % of the training episodes timed out, mean of the last stall_batches batches
stall_batches: 5
lr_at_target: null             # the learning rate once every slot is at the target gap (null: lr; constant schedule only)
lr_at_target_after: 0          # env-steps at the target gap before lr_at_target applies (0: at once)
critic_coeff: 1.0
max_grad_norm: 1.0
lr_schedule: constant    # constant | kl_adaptive (lr follows the minibatch KL towards desired_kl)
desired_kl: 0.01
lr_min: 1.0e-5
lr_max: 1.0e-3
target_kl: 0.05          # stop a batch's update once a minibatch's approximate KL exceeds this (null: off)
reward_scale: 0.001     # rewards x this for the optimiser; logged returns stay in SPEC units
value_norm: false       # RunningValueNorm inside MAPPOLoss
normalize_advantage: true  # standardise advantages per robot over each minibatch (MAPPOLoss's default)
actor_ema: null         # decay a batch of a moving average of the actor's weights: what the evaluation, best.pt and ship use (null: off)
team_reward: true       # optimiser reward = the robots' mean: the yielder shares the leader's arrival (a reported deviation; logs keep per-robot SPEC rewards)
aux_gap_coeff: 0.0       # ours, off: an auxiliary loss teaching the actor's map encoder the gap's position (privileged labels, training only; giveway/training/aux_gap.py)
collector: single        # single | multi_sync
workers: 2
torch_threads: 2
reuse_freed_memory: true  # glibc: large tensors from a heap kept for reuse, not mmapped afresh (training 1.02-1.19x; README, Performance)
