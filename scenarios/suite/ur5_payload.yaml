# suite-version: 2
# suite-joint: shoulder_lift_joint
# suite-short: duration=2.5
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: a 6-DOF arm braking a fast move with a known 5 kg payload: the shoulder saturates
# on a moving reference with no disturbance (d = 0), so Theorem 1 holds exactly though M(q) varies.
# A copy of scenarios/ur5_payload.yaml; `dawr-mj check` gates the original's claims there and the suite's
# conclusions here (the expect: block below; the suite itself runs every law, not this list).
# A UR5 carries 5 kg (its rated payload) and swings its shoulder down towards the horizontal in
# 0.8 s. Near the horizontal the payload's gravity leaves the shoulder only a small margin
# (eq. 10: 150 N m minus about 105 N m of gravity), so braking the move saturates it. The model
# knows the payload (d = 0), so with DAW Theorem 1 holds exactly even though M(q) varies.
name: ur5_payload
description: "UR5 with a 5 kg payload, 1 rad shoulder and pan move in 0.8 s: the shoulder saturates"
duration: 4.0
robot:
  name: ur5
  initial_q: [0.0, -1.2, 0.3, -1.57, 0.0, 0.0]
  payload: {mass: 5.0, point: [0.0, 0.05, 0.0], radius: 0.06, known: true}
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 2.0, viscous: 1.0}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
reference:
  kind: minimum_jerk
  moves:
    - {to: [1.0, 1.0, 0.0, 0.0, 0.0, 0.0], start: 0.5, duration: 0.8}
compensators: [none, daw]
metrics:
  release_time: 1.3            # the end of the move
  settling_band: 0.01
# The suite's conclusions on the payload, kept by `dawr-mj check` (full length, shoulder_lift_joint):
# overshoot none 0.340 rad, daw 0.0009 rad (0.0026 x none); J(daw) / J(none) ~ 1e-31: d = 0, so
# Theorem 1 holds though M(q) varies.
expect:
  none:
    overshoot: {joints: {shoulder_lift_joint: {min: 0.2}}}   # the scenario winds up
  daw:
    overshoot: {joints: {shoulder_lift_joint: {relative_to: none, max_ratio: 0.02}}}
    J: {joints: {shoulder_lift_joint: {relative_to: none, max_ratio: 1.0e-12}}}   # Theorem 1: exact
