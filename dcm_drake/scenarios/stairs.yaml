# The paper's staircase (Fig. 17): height differences [+12, +12, +12, -12, -12, -12,
# +10, +5, +3, -18] cm, one tread (0.30 m deep) per step, both feet on the last tread.
#   dcm-walk walk stairs --plots out/stairs
name: stairs
description: The Fig. 17 staircase, one tread per step, heel-to-toe generator.
terrain: !Staircase
  height_differences: [0.12, 0.12, 0.12, -0.12, -0.12, -0.12, 0.10, 0.05, 0.03, -0.18]
  tread_depth: 0.30
  first_tread_x: 0.30
  width: 1.2
plan: !TerrainSteps
  first_foot: right
  step_width: 0.19
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
controller:
  generator: ht
  # The CoM 5 cm lower than in the nominal stance: stepping 18 cm down from a tread
  # then needs 0.83 m of the 0.88 m leg instead of a stretched knee.
  delta_z_vrp: 0.78
  swing_clearance: 0.05
