# suite-version: 2
# suite-joint: joint4
# suite-short: duration=3.5
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: a 7-DOF arm no other scenario uses (UFactory xArm7) lifts its arm (shoulder
# joint2 and elbow joint4 over 2 s) while a person pushes down on the flange with 80 N on
# [1, 2.5) s. Push and gravity together exceed the elbow's 30 N m and the shoulder's 50 N m
# during the lift (without AW joint4 is at its limit 28 % of the run, joint2 17 %), so the lift
# stalls; after the release the wound-up integrators throw the arm past the reference. The
# table reads joint4, the joint held at its limit longest. A moving reference during the
# saturation, on an arm whose M(q) changes along the lift.
name: xarm7_lift_push
description: "xArm7 lifting in 2 s, pushed down with 80 N on [1, 2.5) s: the shoulder saturates"
duration: 5.0
robot:
  name: xarm7
  initial_q: [0.0, 0.3, 0.0, 0.8, 0.0, 0.5, 0.0]
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
reference:
  kind: minimum_jerk
  moves:
    - {to: [0.0, -0.3, 0.0, -0.4, 0.0, 0.0, 0.0], start: 0.5, duration: 2.0}
disturbances:
  - {kind: ee_wrench, force: [0.0, 0.0, -80.0], start: 1.0, end: 2.5}
compensators: [none, daw]
metrics:
  settling_band: 0.01          # 0.01 rad
# The claim, checked by `dawr-mj check`. Measured at 1 ms, joint4: overshoot none 0.392 rad, daw
# 5e-8 rad; two-sided peak error after the release none 0.392, daw 0.060 rad. Not claimed: the
# wrist (joint6) whose peak error after the release is larger with daw (0.76 rad) than without
# (0.68 rad), and joint5's overshoot (daw 0.144, none 0.091 rad).
expect:
  none:
    overshoot: {joints: {joint4: {min: 0.3}}}               # without AW the elbow swings past
  daw:
    overshoot: {joints: {joint4: {max: 0.01, relative_to: none, max_ratio: 0.05}}}
    peak_error_after_release: {joints: {joint4: {relative_to: none, max_ratio: 0.3}}}
