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
compensators: [none, daw, conditional, backcalc]
metrics:
  settling_band: 0.5           # 0.5 N on f_e (and the same number for the pose outputs)
# The claim, checked by `dawr-mj check`. Measured at 1 ms, force overshoot after the release:
# daw 4.60 N (the unsaturated twin 4.25 N), conditional 7.71 N, backcalc 0.15 N; peak |x_c| of
# f_e daw 0.31 N s (the twin 0.16 N s). These rows are robust: an initial state 1e-9 of each
# joint's range away moves their metrics by less than 1e-5, relative (`dawr_mj.analysis.sensitivity`). Without
# compensation the run is chaotic: its six wound-up integrators drive six or seven joints into
# saturation and the hand crashes into the wall again and again, and a hair's change of the
# initial state (or a MuJoCo release) gives another crash: the overshoot is 435 N here and 344 N
# from the perturbed initial state (642 N under older MuJoCo releases), peak |x_c| of f_e 9.8 and
# 11.4 N s, J of f_e 94 and 112. What is robust is its size, hundreds of newtons, and so no bound
# below is relative to it. Pulls of 31 and 33 N or k_e = 4990 N/m crash as hard (none 343-669 N
# over the three and their perturbed runs; daw 4.45, 4.77, 4.59 N; backcalc 3.9, 2.6, 0.14 N;
# conditional 5.0 and 7.1 N, but at 33 N it crashes too, 56 N and 118 N in the two runs), and so
# does a 20 N pull (399 and 434 N; earlier MuJoCo releases gave anything from 0 to 455 N there,
# which is why the pull is 32 N). J of f_e with DAW, 5.7e-3 N^2 s^3, is not round-off: the pull
# is a disturbance with M(q) varying (Remark 1), the hand leaves the wall, the force is measured
# one step late, and the continuous task-space form keeps Theorem 1 only to O(h)
# (dawr_mj.control.task_space).
expect:
  none:
    # a physical floor: 100 N is below both crashes (435 and 344 N) by more than a factor of 1.5
    overshoot: {joints: {f_e: {min: 100.0}}}        # without AW: the hand crashes back
  daw:
    overshoot: {joints: {f_e: {max: 10.0, relative_to: unsaturated, max_ratio: 1.25}}}   # 4.60 N: 1.08 x the twin's
    peak_error_after_release: {joints: {f_e: {max: 10.0}}}   # two-sided: the force never strays
    peak_abs_xc: {joints: {f_e: {max: 1.0}}}       # 0.31 N s [N s]; none's 9.8-11.4
    J: {joints: {f_e: {max: 0.02}}}                # 5.7e-3 [N^2 s^3]; none's 94-112
  conditional:
    overshoot: {joints: {f_e: {max: 20.0}}}        # 7.71 N
  backcalc:
    overshoot: {joints: {f_e: {max: 10.0}}}        # 0.15 N
