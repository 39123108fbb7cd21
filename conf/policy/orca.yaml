# policy=orca: see giveway/policies/ and README "Baselines".
name: orca
checkpoint: null
params: {}
