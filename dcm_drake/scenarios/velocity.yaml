# A velocity command: 0.2 m/s forward while turning at 0.3 rad/s for 8 s (an arc of
# 10 steps, unicycle-style), then the feet close. Footsteps planned by !Velocity.
#   dcm-walk walk velocity --set plan.velocity=[0.3,0,0]
name: velocity
description: 8 s of the command (0.2 m/s, 0, 0.3 rad/s), then stop (!Velocity).
terrain: !FlatGround {}
plan: !Velocity
  velocity: [0.2, 0.0, 0.3]
  duration: 8.0
timing:
  t_step: 0.8
  t_ds: 0.2
  t_initial_transfer: 0.8
controller:
  generator: cds
