# A goal behind and to the side: 1 m back and 0.5 m to the left, same heading. The
# planner walks backwards and sideways at once (8 steps; turning around would take 24).
#   dcm-walk walk behind_side --record out/behind_side.html
name: behind_side
description: Walk to a stance 1 m behind and 0.5 m to the left (!WalkTo, path auto).
terrain: !FlatGround {}
plan: !WalkTo
  goal: [-1.0, 0.5, 0.0]
  path: auto
  backward_step_length: 0.15
  side_step: 0.08
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
controller:
  generator: cds
