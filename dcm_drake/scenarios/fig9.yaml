# The plan of Fig. 9 (Section IV-D) walked by the humanoid: four 0.5 m steps, right foot
# first, width 0.2 m, t_step 0.8 s, t_DS 0.2 s, alpha 0.5, a 0.8 s initial transfer.
# The one definition of this plan: `dcm-walk fig9` (the analytic comparison of the three
# generators, experiments/fig9.py) builds it from this file with the table's 0.15 m foot;
# the walk uses the robot's own 0.22 m foot.
#   dcm-walk walk fig9 --generator disc|cds|ht --plots out/fig9_walk
name: fig9
description: The Fig. 9 plan (four 0.5 m steps) on the humanoid, heel-to-toe generator.
plan: !StraightWalk
  n_steps: 4
  step_length: 0.5
  step_width: 0.2
  first_foot: right
timing:
  t_step: 0.8
  t_ds: 0.2
  alpha_ds_ini: 0.5
  alpha_ht: 0.5
  t_initial_transfer: 0.8
controller:
  generator: ht
