# SPEC 9 B: after the give-way, the leader is scripted to reverse from 3 s to 8 s -> the
# follower reverses with it ("cooperative reverse").
name: B
description: the leader reverses from 3 s to 8 s
separation: 2.0
poses: null
goals: null
script:
  - {robot: leader, start: 3.0, end: 8.0, action: reverse, speed: 0.5}
expect: [give_way, cooperative_reverse]
