# suite-version: 2
# suite-joint: f_e
# suite-short: duration=5.0 disturbances.0.end=3.0 plant.timestep=0.0002
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: the paper's sec. 5.2 as printed: 1-DOF force control against a 1000 N/m wall, a 98 N
# pull saturates the actuator for 5 s; a stiff loop (pole near -750 1/s) at h = 0.1 ms.
# A copy of scenarios/paper_force.yaml; `dawr-mj check` gates the original's claims there and the suite's
# conclusions here (the expect: block below; the suite itself runs every law, not this list).
# Section 5.2 of the paper: force control of the slider against a compliant wall (k_e = 1000 N/m),
# pushed away by a 98 N disturbance for 1 s <= t < 6 s.
name: paper_force
description: "Sec. 5.2: force control, K_P 10, K_D 5, K_I 10, wall 1000 N/m, 98 N on [1, 6) s"
duration: 10.0
robot:
  name: slider
  effort_limit: 100.0
plant:
  timestep: 0.0001             # the loop has a pole near -750 1/s: 0.1 ms
  integrator: euler
  friction: {law: eq4, coulomb: 25.0, viscous: 48.54}
  wall:
    point: [0.05, 0.0, 0.0]    # the wall's face touches the carriage's contact sphere at q = 0
    normal: [-1.0, 0.0, 0.0]
    stiffness: 1000.0          # k_e [N/m]
    damping: 0.0
    end_effector: {body: carriage, point: [0.04, 0.0, 0.0], radius: 0.01}
controller:
  output: force
  gains: {level: force, kp: 10.0, kd: 5.0, ki: 10.0}   # eq. (42): times k_e / M
reference:
  kind: prefiltered_step
  step: 50.0                   # r = 50 N
  prefilter: {a1: 11.4, a0: 130.0}   # eq. (44)
disturbances:
  - {kind: joint_force, joint: slider, value: 98.0, start: 1.0, end: 6.0}
compensators:
  - none
  - daw
  - {name: backcalc_200ms, class: "dawr_mj.compensators.backcalc:BackCalculation", tracking_time: 0.2}   # the issue's tuned T_t
metrics:
  settling_band: 1.0           # 1 N
# The suite's conclusions on 5.2, kept by `dawr-mj check` (measured at full length, f_e):
# overshoot none 38.9 N, daw 2.75 N (0.071 x none); backcalc at T_t = 0.2 s 2.48 N (0.90 x daw),
# settling 3.66 s against daw's 2.36 s (1.55 x): where DAW loses on overshoot, it settles sooner.
expect:
  none:
    overshoot: {min: 30.0}                                   # the scenario winds up
  daw:
    overshoot: {relative_to: none, max_ratio: 0.15}          # DAW removes most of the overshoot
  backcalc_200ms:
    overshoot: {relative_to: daw, max_ratio: 0.97}           # where DAW loses: the tuned backcalc's is smaller
    settling_time: {relative_to: daw, min_ratio: 1.3}        # and why DAW still wins: it settles sooner
