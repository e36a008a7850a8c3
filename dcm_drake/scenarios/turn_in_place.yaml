# Turn in place: the humanoid turns half around on the spot (11 steps of 0.29 rad and a
# closing step) and stands facing back. Footsteps planned by !WalkTo (core/footstep_planner.py).
#   dcm-walk walk turn_in_place --record out/turn_in_place.html
name: turn_in_place
description: Turn 180 degrees in place (!WalkTo goal [0, 0, pi]).
terrain: !FlatGround {}
plan: !WalkTo
  goal: [0.0, 0.0, 3.14159265]
  path: arc            # a turn in place is the constant-twist motion to this goal
  turn_per_step: 0.3
  step_width: 0.19
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
controller:
  generator: cds
