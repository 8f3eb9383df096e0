# suite-version: 2
# suite-joint: shoulder
# suite-short: duration=2.0
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: a 2-link planar arm (dawr_mj/robot/models/two_link) steps both joints by 1 rad in a
# vertical plane. The step alone saturates both actuators (the PID asks about 3 wn^2 M = 70 N m
# of the shoulder's 30 N m), with no disturbance: the classical windup of a large set-point
# change, with gravity and coupled inertia M(q) that change along the move.
name: two_link_step
description: "2-link planar arm, 1 rad step on both joints: both actuators saturate on the step"
duration: 4.0
robot:
  name: two_link              # dawr_mj/robot/models/two_link: shoulder 30 N m, elbow 10 N m
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.2, viscous: 0.1}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
reference:
  kind: prefiltered_step
  step: [1.0, 1.0]
  prefilter: {a1: 40.0, a0: 400.0}   # a fast prefilter: the step still demands far beyond the limits
compensators: [none, daw]
metrics:
  settling_band: 0.01          # 0.01 rad
# The claim, checked by `dawr-mj check`. Measured at 1 ms, shoulder: overshoot none 0.0707 rad,
# daw 6.6e-5 rad (the twin's own: 6.7e-5); J(daw) / J(none) ~ 4e-29 on both joints, round-off:
# no disturbance and exact friction compensation make d = 0, so Theorem 1 holds though M(q) varies.
expect:
  none:
    overshoot: {joints: {shoulder: {min: 0.05}}}           # without AW the shoulder swings past
  daw:
    overshoot: {joints: {shoulder: {max: 0.001, relative_to: none, max_ratio: 0.01}}}
    J: {relative_to: none, max_ratio: 1.0e-12}             # Theorem 1 (d = 0): exact
