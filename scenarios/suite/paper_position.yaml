# suite-version: 2
# suite-joint: slider
# suite-short: duration=6.0
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: the paper's sec. 5.1 as printed: 1-DOF position control, a 98 N push saturates the
# actuator for 3 s; DAW's Theorem 1 holds exactly (constant M, d = 0 for the compensator).
# A copy of scenarios/paper_position.yaml; `dawr-mj check` gates the original's claims there and the suite's
# conclusions here (the expect: block below; the suite itself runs every law, not this list).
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
  timestep: 0.001              # 1 ms is faithful for this slow loop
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
compensators:
  - none
  - daw
  - {name: backcalc_2ms, class: "dawr_mj.compensators.backcalc:BackCalculation", tracking_time: 0.002}   # the overshoot-best T_t
metrics:
  settling_band: 0.002         # 2 mm
# The suite's conclusions on 5.1, kept by `dawr-mj check` (measured at full length, slider):
# overshoot none 0.239 m, daw 0.0305 m (0.13 x none); backcalc at T_t = 2 ms 0.0321 m (1.05 x daw)
# with more deflection during the push (peak error after the release 0.063 against 0.044 m);
# J(daw) / J(none) ~ 1e-30: Theorem 1 holds (constant M, d = 0 for the compensator).
expect:
  none:
    overshoot: {min: 0.2}                                    # the scenario winds up
  daw:
    overshoot: {relative_to: none, max_ratio: 0.2}           # DAW removes most of the overshoot
    J: {relative_to: none, max_ratio: 1.0e-12}               # Theorem 1: exact
  backcalc_2ms:
    # the tuned back-calculation comes within 15 % of DAW's overshoot, and DAW stays ahead
    overshoot: {relative_to: daw, min_ratio: 1.0, max_ratio: 1.15}
    peak_error_after_release: {relative_to: daw, min_ratio: 1.2}   # at the price of the deflection
