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
compensators: [none, daw]
metrics:
  settling_band: 1.0           # 1 N
# The paper's claims (sec. 5.2), checked by `dawr-mj check`. Measured at 0.1 ms: overshoot none
# 38.9 N, daw 2.75 N (ratio 0.071); peak |x_c| none 160, daw 10.2 (ratio 0.064). J(daw) / J(none)
# is 5e-11, not round-off: the wall force is measured one step late and contact acts, so
# Theorem 1's identity does not hold exactly and J is small but not zero.
expect:
  none:
    overshoot: {min: 30.0}                 # without AW: big overshoot after the release at 6 s
  daw:
    overshoot: {max: 3.5, relative_to: none, max_ratio: 0.1}
    peak_abs_xc: {relative_to: none, max_ratio: 0.1}
    J: {relative_to: none, max_ratio: 1.0e-9}
