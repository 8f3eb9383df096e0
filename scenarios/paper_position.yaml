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
compensators: [none, daw]
metrics:
  settling_band: 0.002         # 2 mm
# The paper's claims (sec. 5.1, Theorem 1), checked by `dawr-mj check`. Measured at 1 ms:
# overshoot none 0.239 m, daw 0.0305 m (ratio 0.128); peak |x_c| none 0.130, daw 0.0324
# (ratio 0.25); J(daw) / J(none) ~ 1e-30, round-off (Theorem 1, exact: README's "Discretised so that
# Theorem 1 stays exact").
expect:
  none:
    overshoot: {min: 0.2}                  # without AW the integrator winds up: big overshoot
  daw:
    overshoot: {max: 0.04, relative_to: none, max_ratio: 0.2}
    peak_abs_xc: {relative_to: none, max_ratio: 0.35}   # small x_c
    J: {relative_to: none, max_ratio: 1.0e-12}          # Theorem 1: x_c equals the twin's
