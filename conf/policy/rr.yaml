# policy=rr: see giveway/policies/ and README "Baselines".
name: rr
checkpoint: null
params: {}
