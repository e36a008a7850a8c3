# An arc: a quarter circle of radius 1 m to a stance at (1, 1) facing +y, turning while
# walking (8 steps). Footsteps planned by !WalkTo.
#   dcm-walk walk arc --record out/arc.html
name: arc
description: A quarter-circle arc to (1, 1) facing +y (!WalkTo, path arc).
terrain: !FlatGround {}
plan: !WalkTo
  goal: [1.0, 1.0, 1.57079633]
  path: arc
  step_length: 0.25
  turn_per_step: 0.3
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
controller:
  generator: cds
