# suite-version: 2
# suite-joint: panda_joint6
# suite-short: duration=5.0
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: a 7-DOF arm holding a pose under a 120 N push on the hand for 3 s: joint 6 saturates
# for the whole window (Remark 1: M(q) varies under the push, so J is bounded, not zero).
# A copy of scenarios/panda_push.yaml; `dawr-mj check` gates the original's claims there and the suite's
# conclusions here (the expect: block below; the suite itself runs every law, not this list).
# Section 5.1 on an arm: a Panda holds a pose and a person leans on its hand with 120 N for 3 s.
# The push needs 0.098 m x 120 N + G_6 = 14.2 N m at joint 6 against its 12 N m limit (condition 11),
# so that joint saturates for the whole window and the arm is pushed away; after the release the
# wound-up integrator without compensation swings joint 6 far past the pose.
name: panda_push
description: "Panda held at a pose, 120 N down on the hand on [1, 4) s: joint 6 saturates"
duration: 7.0
robot:
  name: panda                  # fingers locked closed (registered default)
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}   # triple pole at -15 rad/s per joint
reference:
  kind: prefiltered_step
  step: 0.0                    # hold the initial pose
disturbances:
  - {kind: ee_wrench, body: panda_hand, force: [0.0, 0.0, -120.0], start: 1.0, end: 4.0}
compensators: [none, daw, conditional]
metrics:
  settling_band: 0.01          # 0.01 rad
# The suite's conclusions on the push, kept by `dawr-mj check` (full length, panda_joint6):
# overshoot none 1.94 rad, daw 0.055 rad (0.028 x none), conditional 0.043 rad (0.78 x daw), and
# conditional closer to the twin (tracking_deviation 0.214 against 0.268 rad s^0.5, 0.80 x daw):
# under a push d != 0 and M(q) changes (Remark 1), and DAW loses to conditional integration.
expect:
  none:
    overshoot: {joints: {panda_joint6: {min: 1.0}}}          # the scenario winds up
  daw:
    overshoot: {joints: {panda_joint6: {relative_to: none, max_ratio: 0.1}}}
  conditional:
    overshoot: {joints: {panda_joint6: {relative_to: daw, max_ratio: 0.9}}}              # where DAW loses
    tracking_deviation: {joints: {panda_joint6: {relative_to: daw, max_ratio: 0.9}}}
