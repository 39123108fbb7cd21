# policy=rr: see giveway/policies/ and README "Baselines".
name: rr
checkpoint: null
params: {}
eval_trials: null   # the method's own default evaluation (see hybrid_astar)
eval_gaps: null
