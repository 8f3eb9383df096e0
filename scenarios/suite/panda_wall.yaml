# suite-version: 2
# suite-joint: panda_joint6
# suite-short: duration=4.5
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: contact: a Panda pressed into a 5000 N/m wall, then retracted; the wall holds joint 6
# in saturation and the windup shows on leaving the wall.
# A copy of scenarios/panda_wall.yaml; `dawr-mj check` gates the original's claims there and the suite's
# conclusions here (the expect: block below; the suite itself runs every law, not this list).
# A Panda drives its hand into a wall 3 cm ahead and is then retracted. The reference lies 5 cm
# behind the wall's face; joint 6 saturates while the hand presses on the wall (about 48 N at
# 5000 N/m), and the integrator winds up until the reference retracts at t = 3 s.
name: panda_wall
description: "Panda pressed into a 5000 N/m wall on [1.5, 3) s, then retracted over [3, 4) s"
duration: 6.0
robot:
  name: panda
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
  wall:
    point: [0.534, 0.0, 0.4]   # the fingertip sphere (x = 0.484 m at the initial pose) is 3 cm short
    normal: [-1.0, 0.0, 0.0]
    stiffness: 5000.0          # [N/m]
    damping: 50.0              # [N s/m]
    end_effector: {body: panda_hand, point: [0.0, 0.0, 0.1], radius: 0.02}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
reference:
  kind: minimum_jerk
  moves:                       # joints 2, 4, 6 move the fingertip 8 cm along +x at fixed height
    - {to: [0.0, 0.2534, 0.0, 0.2473, 0.0, -0.0061, 0.0], start: 0.5, duration: 1.0}
    - {to: 0.0, start: 3.0, duration: 1.0}
compensators: [none, daw]
metrics:
  release_time: 3.0            # the retraction starts
  settling_band: 0.01
# The suite's conclusion on the wall, kept by `dawr-mj check` (full length, panda_joint6):
# overshoot none 0.385 rad, daw 0.170 rad (0.44 x none; the twin's own is 0.300 rad).
expect:
  none:
    overshoot: {joints: {panda_joint6: {min: 0.3}}}          # the scenario winds up
  daw:
    overshoot: {joints: {panda_joint6: {relative_to: none, max_ratio: 0.6}}}
