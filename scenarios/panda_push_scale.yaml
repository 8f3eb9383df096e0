# panda_push with direction-preserving saturation: when joint 6 needs more than its 12 N m, the
# whole torque vector is shrunk by one factor (plant.saturation.policy: scale) instead of joint 6
# alone being clipped. The scaling drags every joint, gravity holding included: without
# compensation the wound-up joint 6 keeps the vector scaled down, the arm sags (2.8 rad off the
# pose at t = 3 s), more joints wind up, and after the release the arm runs away. DAW, fed
# u - scaled(u), keeps every joint within 0.08 rad of the pose after the release (0.17 rad with
# clip). 5 s instead of panda_push's 7: clip's metrics are the same either way, but with scale the
# uncompensated arm, which has no joint stops, spins up after about 5.5 s until its command passes
# 1e10 (diverged at t = 6.95 s), and that spin-up is chaotic (a change in the last bit moves it).
name: panda_push_scale
description: "panda_push with the torque vector scaled into the limits (direction kept), not clipped"
duration: 5.0
robot:
  name: panda                  # fingers locked closed (registered default)
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
  saturation: {policy: scale}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}   # triple pole at -15 rad/s per joint
reference:
  kind: prefiltered_step
  step: 0.0                    # hold the initial pose
disturbances:
  - {kind: ee_wrench, body: panda_hand, force: [0.0, 0.0, -120.0], start: 1.0, end: 4.0}
compensators: [none, daw]
metrics:
  settling_band: 0.01          # 0.01 rad
expect:
  none:
    peak_error_after_release: {joints: {panda_joint2: {min: 1.0}, panda_joint4: {min: 1.0}}}  # 2.49, 2.02 rad
  daw:
    overshoot: {max: 0.1}                                 # measured 0.001-0.052 rad (clip: 0-0.055)
    peak_error_after_release: {max: 0.15}                 # measured 0.079 rad, joint 6 (clip: 0.171)
    J: {relative_to: none, max_ratio: 0.005}              # measured <= 7.7e-4 (joint 6)
