# suite-version: 2
# suite-joint: f_e
# suite-short: duration=4.5 disturbances.0.end=3.0
# suite-variant: tanh controller.friction_estimate.shape=tanh controller.friction_estimate.smoothing_velocity=0.01
# Benchmark suite: task-space force control: a Panda presses 20 N on a wall and is pulled away with 32 N;
# the output is the contact force f_e, the others the hand's pose.
# A copy of scenarios/panda_force_wall.yaml; `dawr-mj check` gates the original's claims there and the suite's
# conclusions here (the expect: block below; the suite itself runs every law, not this list).
# Section 5.2 on an arm, in task space: a Panda presses its fingertip sphere on a compliant wall
# (5000 N/m) with a force ramped to 20 N by the prefilter of eq. (44), holding the tangential
# position and the orientation of its hand; the seventh joint direction is a posture task.
# A person pulls the hand away from the wall with 32 N on [1.5, 4.5) s: joint 6 needs about
# 52 N x 0.197 m + G_6 = 12.7 N m against its 9.6 N m limit (effort_scale 0.8; condition 11)
# and saturates for the whole window; the light arm cannot hold the wall, with or without
# anti-windup. What differs is the return after the release.
name: panda_force_wall
description: "Panda pressing 20 N on a 5000 N/m wall in task space, pulled with 32 N on [1.5, 4.5) s"
duration: 7.0
robot:
  name: panda                  # fingers locked closed (registered default)
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
  effort_scale: 0.8            # a lighter arm: 69.6 N m (joints 1-4), 9.6 N m (joints 5-7)
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
  wall:
    point: [0.50371, 0.0, 0.4]   # the sphere (centre x = 0.48371 m at initial_q, r = 0.02 m) just touches
    normal: [-1.0, 0.0, 0.0]
    stiffness: 5000.0          # k_e [N/m]
    damping: 0.0               # f_e = k_e pen, as the output's model assumes
    end_effector: {body: panda_hand, point: [0.0, 0.0, 0.1], radius: 0.02}
controller:
  output: task_force           # y = [f_e, t1, t2, rx, ry, rz]
  # triple poles per output: -100 rad/s for the force (the 32 N pull is 32 k_e / Lambda_n =
  # 1.5e5 N/s^2 of output acceleration, Lambda_n = 1.07 kg; at -15 rad/s the unsaturated twin
  # itself loses the wall), -15 rad/s for position and orientation
  gains: {level: frequency, wn: [100.0, 15.0, 15.0, 15.0, 15.0, 15.0]}
  task:
    posture: {kp: 25.0, kd: 10.0}       # null-space posture towards initial_q
reference:
  kind: prefiltered_step
  step: [20.0, 0.0, 0.0, 0.0, 0.0, 0.0]   # f_d: 20 N through eq. (44); hold the pose
  prefilter: {a1: 11.4, a0: 130.0}
disturbances:
  - {kind: ee_wrench, body: panda_hand, point: [0.0, 0.0, 0.1], force: [-32.0, 0.0, 0.0], start: 1.5, end: 4.5}
compensators:
  - none
  - daw
  - conditional
  - backcalc                                                 # its default T_t = sqrt(kd / ki)
  - {name: backcalc_26ms, class: "dawr_mj.compensators.backcalc:BackCalculation", tracking_time: 0.026}   # about the suite scan's best (0.02599 s)
metrics:
  settling_band: 0.5           # 0.5 N on f_e (and the same number for the pose outputs)
# The suite's conclusions on the task-space force, kept by `dawr-mj check` (full length, f_e):
# overshoot daw 4.60 N, against hundreds of newtons without compensation, whose crash is chaotic
# (435 N here, 344 N from an initial state 1e-9 of each joint's range away, 642 N under older
# MuJoCo releases: `dawr_mj.analysis.sensitivity`), so both are bounded physically, not one relative to
# the other; backcalc at its default 0.149 N (0.032 x daw),
# though its two-sided peak error after the release is 17.9 N (3.9 x daw's 4.60): it undershoots
# instead; backcalc at T_t = 26 ms is closer to the twin, tracking_deviation 10.3 against 11.6 N s^0.5
# (0.89 x daw). Near T_t = 26 ms the numbers move with T_t (0.0261 s: 9.97; 0.02599 s: 9.52): the
# bound keeps the conclusion (closer than DAW), not the digits.
expect:
  none:
    overshoot: {joints: {f_e: {min: 100.0}}}   # the scenario winds up: 100 N is below both crashes by 1.5x
  daw:
    overshoot: {joints: {f_e: {max: 10.0}}}    # 4.60 N: a tenth of none's floor
  backcalc:
    overshoot: {joints: {f_e: {relative_to: daw, max_ratio: 0.2}}}   # where DAW loses: overshoot
    peak_error_after_release: {joints: {f_e: {relative_to: daw, min_ratio: 2.0}}}   # ...one-sided only
  backcalc_26ms:
    tracking_deviation: {joints: {f_e: {relative_to: daw, max_ratio: 0.95}}}   # closer to the twin
