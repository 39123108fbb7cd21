# Deterministic evaluation at the target gap during training (no sensor noise), so curves
# from different ablations are comparable.
every_batches: 10
episodes: 32
gap_width: 0.85
num_envs: 16
noisy: false       # also evaluate under the training's noise profile, every episode noisy (eval_noisy/*)
live: false        # with algo.actor_ema: also evaluate the live actor (eval_live/*)
