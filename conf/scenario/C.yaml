# SPEC 9 C: both robots scripted straight at the gap for 2 s, then the policy takes over ->
# "gap alignment" (a sharp turn; the follower reverses slightly to line up).
name: C
description: both drive straight for 2 s, then the policy takes over
separation: 2.4
poses: null
goals: null
script:
  - {robot: "0", start: 0.0, end: 2.0, action: straight, speed: 0.6}
  - {robot: "1", start: 0.0, end: 2.0, action: straight, speed: 0.6}
expect: [gap_alignment]
