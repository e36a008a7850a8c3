# A flat walk with a steady 30 N pull to the left on the torso for 4 s (a cart, a rope, the
# wind), unknown to the plan; the external-wrench observer estimates it (time constant
# 50 ms) and the force QP carries it (Sec. II: the eCMP encodes every external force).
# `--set perturbations.force_windows[0].known=true` tells the controller instead (the DCM
# plan then leans into it, controller.external_force_lean_time_constant);
# `--set controller.external_force_observer=false` leaves it to the DCM feedback (eq. 43).
#   dcm-walk walk pull --plots out/pull
name: pull
description: Ten 0.3 m steps on flat ground with a 30 N lateral pull on the torso from 3 s to 7 s.
plan: !StraightWalk
  n_steps: 10
  step_length: 0.3
  step_width: 0.19
  first_foot: right
controller:
  generator: cds
  external_force_observer: true
perturbations:
  force_windows:
    - {t_start: 3.0, t_end: 7.0, force: [0.0, 30.0, 0.0], body: torso, known: false}
