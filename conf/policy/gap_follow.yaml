# policy=gap_follow: see giveway/policies/ and README "Baselines".
name: gap_follow
checkpoint: null
params: {}
