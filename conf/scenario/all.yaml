# scenario=all: A, B, C and D in turn, and a gallery page (results/behaviours/index.md).
name: all
description: every scenario
separation: null
poses: null
goals: null
script: []
expect: []
