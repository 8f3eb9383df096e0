# Model-recovery anti-windup (compensators.mraw) against DAW on the Panda push of panda_push.yaml:
# the same pose, the same 120 N on the hand on [1, 4) s, joint 6 saturated for the whole window.
# mraw runs at its defaults (omega = sqrt(kp) = 26 rad/s, zeta = 1); DAW is mraw with the
# controller's own PD gains (omega = 26 rad/s, zeta = 45 / 52 = 0.87), so the two come close.
# The gates are the measured numbers with a margin (per joint: ratio to none, or to daw).
name: panda_push_mraw
description: "Panda push (120 N on the hand on [1, 4) s) with none, daw and mraw"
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
compensators: [none, daw, mraw]
metrics:
  settling_band: 0.01          # 0.01 rad
expect:
  none:
    overshoot: {joints: {panda_joint6: {min: 1.0}}}       # joint 6 winds up and swings far past
  daw:
    overshoot: {relative_to: none, max_ratio: 0.5}        # every joint's overshoot at least halved
    peak_error_after_release: {relative_to: none, max_ratio: 0.5}   # two-sided: no joint runs away
    J: {relative_to: none, max_ratio: 0.01}               # Remark 1: bounded, much smaller
  mraw:
    overshoot: {relative_to: none, max_ratio: 0.2}                  # measured <= 0.12 (joint 7)
    peak_error_after_release: {relative_to: none, max_ratio: 0.5}   # measured <= 0.37 (joint 5)
    J: {relative_to: none, max_ratio: 0.01}                         # measured <= 8.3e-3 (joint 7)
    tracking_deviation: {relative_to: daw, max_ratio: 1.01}         # measured 0.994-0.9994 of DAW's
