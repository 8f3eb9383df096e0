# Section 5.1 of the paper (scenarios/paper_position.yaml) with the controller's friction estimate
# smoothed: f_c tanh(qd / v_s) + sigma_2 qd, v_s = 0.01 m/s, instead of eq. (4)'s f_c sgn(qd).
# The plant keeps eq. (4). While the slider is stuck under the 98 N push it jitters about rest,
# qd flips sign every step, and the exact sgn estimate flips the command u by 2 f_c = 50 N per
# step (paper_position.yaml: max |u_k+1 - u_k| 49.6 N from 1.5 s to 4 s, every law); tanh takes
# that to 8.5 N. What it tests: that this chatter is what hurts conditional integration and fast
# back-calculation. With it gone, conditional comes within 25 % of DAW and back-calculation at
# T_t = 1 ms beats DAW; the price is the exact cancellation: J is no longer zero (Theorem 1 needs
# F_hat = F) and the slider hunts about the reference after release (|e| up to 4 mm after 8 s,
# outside the 2 mm settling band).
name: paper_position_smooth
description: "Sec. 5.1 with a tanh friction estimate (v_s 0.01 m/s): all five laws, backcalc at T_t 1 ms"
duration: 10.0
robot:
  name: slider
  effort_limit: 100.0          # u in [-100, 100] N
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 25.0, viscous: 48.54}
controller:
  output: position
  gains: {level: force, kp: 1000.0, kd: 500.0, ki: 4000.0}   # eq. (35): divided by M = 6.67 kg
  friction_estimate: {shape: tanh, smoothing_velocity: 0.01}  # f_c and sigma_2: the plant's
reference:
  kind: prefiltered_step
  step: 0.1                    # r = 0.1 m
  prefilter: {a1: 11.4, a0: 130.0}   # eq. (37)
disturbances:
  - {kind: joint_force, joint: slider, value: 98.0, start: 1.0, end: 4.0}
compensators:
  - none
  - daw
  - conditional
  - {name: backcalc, tracking_time: 0.001}   # T_t = h; the default sqrt(kd / ki) = 0.354 s
  - clamp
metrics:
  settling_band: 0.002         # 2 mm
# Measured at 1 ms (sign -> tanh, paper_position.yaml with the same laws): overshoot none 0.239 ->
# 0.234 m, daw 0.0305 -> 0.0312, conditional 0.0451 -> 0.0379, backcalc (T_t 1 ms) 0.0367 ->
# 0.0298, clamp 0.0461 -> 0.0458; peak_torque_rate of the applied force 50 000 N/s (every law) ->
# 13 300-22 200 N/s (the largest steps now fall at the push's onset, not while stuck). Which step
# is the largest is sensitive to a hair's change of the initial state (1e-9 of the range moves
# DAW's from 21 200 to 13 300 N/s: `dawr_mj.analysis.sensitivity`), so its bound clears both by 1.5x; the
# overshoots move by less than 0.03 %.
expect:
  none:
    overshoot: {min: 0.2}                                      # the integrator still winds up
    peak_torque_rate: {max: 35000.0}                           # with sgn 49 600 N/s, every row
  daw:
    overshoot: {max: 0.035, relative_to: none, max_ratio: 0.2}
    peak_torque_rate: {max: 35000.0}
  conditional:
    overshoot: {max: 0.04, relative_to: daw, max_ratio: 1.25}  # 1.21; with sgn 1.48
    peak_torque_rate: {max: 35000.0}
  backcalc:
    overshoot: {relative_to: daw, max_ratio: 0.98}             # 0.953: beats DAW; with sgn 1.20
    peak_torque_rate: {max: 35000.0}
  clamp:
    peak_torque_rate: {max: 35000.0}
  unsaturated:
    peak_torque_rate: {max: 35000.0}
