# policy=hybrid_astar: Hybrid A* on each robot's own map, replanned every control step.
# params are HybridAStar's keyword arguments (e.g. policy.params.max_expansions=3000).
name: hybrid_astar
checkpoint: null
params: {}
