# Section VIII-A (dcm-walk pip): the prismatic inverted pendulum walks over the 3-D
# terrain with eCMP projection and step adjustment, under the paper's perturbations.
# Keys: the fields of dcm_drake.experiments.pip.PipScenarioParams (tuples as lists);
# omitted ones keep the paper's values.
#   dcm-walk pip --plots out/pip --record out/pip.html
name: pip
description: The PIP walk of Section VIII-A with the paper's force and pushes.
pip:
  terrain: ""                 # "": models/terrain/pip_terrain.yaml; "flat"; or a terrain YAML
  n_steps: 24
  step_length: 0.3
  step_width: 0.2
  t_step: 0.5
  mass: 60.0
  delta_z_vrp: 0.8
  k_xi: 8.0
  force_N: 58.86              # the unknown lateral force, from 2.25 s to 6.75 s
  force_direction: [0.0, 1.0, 0.0]
  force_window: [2.25, 6.75]
  lateral_push_mps: 1.0
  lateral_push_time: 2.75
  vertical_push_mps: 1.0
  vertical_push_time: 3.75
  step_adjustment: true
