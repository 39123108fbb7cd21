# policy=prior: see giveway/policies/ and README "Baselines".
name: prior
checkpoint: null
params: {}
