# Long steps with toe-off (Section IV-B, Fig. 7): six 0.6 m steps with the heel-to-toe
# generator; the rear foot rotates about its toe edge in double support. The sweep over
# step lengths (with and without toe-off) is diagrams/long_steps.py.
#   dcm-walk walk long_steps --plots out/long_steps
name: long_steps
description: Six 0.6 m steps, heel-to-toe generator with toe-off.
plan: !StraightWalk
  n_steps: 6
  step_length: 0.6
  step_width: 0.19
  first_foot: right
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
limits:
  max_step_length: 1.2
controller:
  generator: ht
  toe_off: true
