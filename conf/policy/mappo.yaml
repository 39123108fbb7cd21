# policy=mappo: a trained actor. policy.checkpoint=PATH takes a training checkpoint
# (runs/.../checkpoint.pt) or a shipped policy file; the default is the shipped one.
name: mappo
checkpoint: checkpoints/giveway_mappo.pt
params: {}
eval_trials: null   # the method's own default evaluation (see hybrid_astar)
eval_gaps: null
