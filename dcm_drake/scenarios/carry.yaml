# A flat walk carrying an 8 kg box 5 cm ahead of the torso origin that the controller's
# model does not have (a load of unknown mass properties, Sec. VI: eqs. 40 and 43); the
# external-wrench observer estimates its weight and moment. Without the observer
# (`--set controller.external_force_observer=false`) the robot sinks by the stationary
# error of eq. (43), b m_p g / (m k_xi) = 8 cm.
#   dcm-walk walk carry --plots out/carry
name: carry
description: Ten 0.3 m steps on flat ground carrying an unknown 8 kg payload at the torso.
plan: !StraightWalk
  n_steps: 10
  step_length: 0.3
  step_width: 0.19
  first_foot: right
  close_feet: true   # stand with the feet side by side at the end
controller:
  generator: cds
  external_force_observer: true
perturbations:
  payloads:
    - {body: torso, mass: 8.0, offset: [0.05, 0.0, 0.0]}
