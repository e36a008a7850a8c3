# A flat walk with a sideways push on the torso in the middle of it: 90 N to the left
# for 0.1 s (an impulse of 9 N s on the 70 kg robot) during the single support of the
# third step; the DCM leaves its reference by ~4 cm and comes back (15 N s topples it).
#   dcm-walk walk push --plots out/push
name: push
description: Six 0.3 m steps on flat ground; a 9 N s push to the left during step 3.
plan: !StraightWalk
  n_steps: 6
  step_length: 0.3
  step_width: 0.19
  first_foot: right
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
controller:
  generator: cds
perturbations:
  pushes:
    - {t_start: 3.05, duration: 0.1, force: [0.0, 90.0, 0.0]}
