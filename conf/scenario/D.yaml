# SPEC 9 D: the leader is scripted to stop from 3 s to 8 s -> the follower waits ("stopping").
name: D
description: the leader stops from 3 s to 8 s
separation: 2.0
poses: null
goals: null
script:
  - {robot: leader, start: 3.0, end: 8.0, action: stop}
expect: [give_way, stopping]
