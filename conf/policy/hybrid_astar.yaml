# policy=hybrid_astar: Hybrid A* on each robot's own map, replanned every control step.
# params are HybridAStar's keyword arguments (e.g. +policy.params.max_expansions=3000).
# Its default evaluation is the paper's: 30 trials at 1.5 m (eval.trials= / eval.gaps= for more).
name: hybrid_astar
checkpoint: null
params: {}
eval_trials: 30
eval_gaps: [1.5]
