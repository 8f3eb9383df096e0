# suite-version: 2
# suite-joint: slider
# suite-short: duration=6.0
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: the paper's sec. 5.1 as printed: 1-DOF position control, a 98 N push saturates the
# actuator for 3 s; DAW's Theorem 1 holds exactly (constant M, d = 0 for the compensator).
# A copy of scenarios/paper_position.yaml without its expect: block (`dawr-mj check` gates the original).
# Section 5.1 of the paper: position control of the 1-DOF slider, pushed by a 98 N disturbance
# for 1 s <= t < 4 s. 98 N + 25 N of Coulomb friction exceed the 100 N limit (condition 11), so
# the actuator saturates for the whole window.
name: paper_position
description: "Sec. 5.1: position control, K_P 1000, K_D 500, K_I 4000, 98 N on [1, 4) s"
duration: 10.0
robot:
  name: slider
  effort_limit: 100.0          # u in [-100, 100] N
plant:
  timestep: 0.001              # 1 ms is faithful for this loop (NOTES.md sec. 4)
  integrator: euler
  friction: {law: eq4, coulomb: 25.0, viscous: 48.54}
controller:
  output: position
  gains: {level: force, kp: 1000.0, kd: 500.0, ki: 4000.0}   # eq. (35): divided by M = 6.67 kg
reference:
  kind: prefiltered_step
  step: 0.1                    # r = 0.1 m
  prefilter: {a1: 11.4, a0: 130.0}   # eq. (37)
disturbances:
  - {kind: joint_force, joint: slider, value: 98.0, start: 1.0, end: 4.0}
compensators: [none, daw]
metrics:
  settling_band: 0.002         # 2 mm
