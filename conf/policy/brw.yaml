# policy=brw: see giveway/policies/ and README "Baselines".
name: brw
checkpoint: null
params: {}
