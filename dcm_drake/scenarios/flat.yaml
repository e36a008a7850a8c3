# The main demo (diagrams/walk.py): the humanoid stands, shifts its weight onto the
# first stance foot (initial transfer), walks ten 0.3 m steps and stops.
#   dcm-walk walk flat --plots out/flat --record out/flat.html
name: flat
description: Ten 0.3 m steps on flat ground, CDS generator.
terrain: !FlatGround {}
plan: !StraightWalk
  n_steps: 10
  step_length: 0.3
  step_width: 0.19     # the robot's hip width
  first_foot: right
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
controller:
  generator: cds
  k_xi: 4.0
