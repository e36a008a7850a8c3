# Rough terrain (diagrams/rough.py): ten columns of 0.30 x 0.19 m flat blocks at heights
# drawn uniformly from +/-5 cm (seed 7; `--seed N` draws another field), one step per
# column on the block tops.
#   dcm-walk walk rough --plots out/rough
name: rough
description: Ten columns of blocks at random heights (+/-5 cm), footholds on the block tops.
terrain: !BlockField
  n_columns: 10
  block_length: 0.30
  block_width: 0.19
  lanes: 2
  height_range: 0.05
  x_start: 0.15
  seed: 7
plan: !TerrainSteps
  first_foot: right
  close_feet: true
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
controller:
  generator: ht
  delta_z_vrp: 0.78
  swing_clearance: 0.05
