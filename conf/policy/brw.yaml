# policy=brw: see giveway/policies/ and README "Baselines".
name: brw
checkpoint: null
params: {}
eval_trials: null   # the method's own default evaluation (see hybrid_astar)
eval_gaps: null
