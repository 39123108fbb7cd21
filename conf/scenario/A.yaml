# SPEC 9 A: start 1.2 m apart -> expect a close call (one robot briefly reverses), then following.
name: A
description: start 1.2 m apart, side by side
separation: 1.2
poses: null
goals: null
script: []
expect: [close_call, following]
