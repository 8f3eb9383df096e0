# The Panda push (panda_push.yaml) on a more realistic arm: 19-bit encoders with 1e-5 rad of
# noise, velocities by the filtered difference of the readings (200 Hz), one sample (1 ms) of
# measurement delay, drives with the Franka Panda's 1000 N m/s rate limit and a 300 Hz lag, and
# the URDF's joint ranges as hard stops. Every effect is seeded, so the run is deterministic.
# What it tests: the anti-windup laws survive the effects together. Without compensation joint 6
# winds up and swings far past the pose and every joint strikes a stop; with DAW no joint
# reaches a stop. DAW and conditional integration tie on joint 6's peak error over noise seeds,
# and DAW keeps the smallest J. The rate limit makes this loop fragile: the unsaturated twin
# itself swings, and on panda_push with the rate limit alone a 50 Hz velocity filter makes the
# twin diverge. A row's numbers do not depend on
# the other rows of its batch (DAW's are the same to the bit beside any compensator list); they
# do depend on the noise's realisation. The numbers over 10 seeds: README's "Effects together"
# block, made by `dawr-mj numbers README.md --with-studies`.
# Every row here, the twin's too, is sensitive (`dawr_mj.analysis.sensitivity`): the encoders'
# quantisation turns a hair's change of the state into a different reading, so an initial state
# 1e-9 of each joint's range away moves DAW's peak errors by about a tenth and none's time on a
# stop by up to a factor of 2, and so would a MuJoCo release. Every bound below is therefore
# physical and clears both runs' values by a factor of 1.5 or more.
name: panda_push_real_arm
description: "Panda push with encoders, noise, filtered velocities, 1 ms delay, 1000 N m/s drives and stops"
duration: 7.0
robot:
  name: panda
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
  joint_limits: true
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
sensing:
  seed: 0
  encoder_counts: 524288        # 2^19 counts per revolution
  position_noise: 1.0e-5        # [rad]
  velocity: {source: filtered_difference, cutoff_hz: 200.0}
  delay: 1                      # control samples (1 ms)
actuation:
  rate_limit: 1000.0            # [N m/s], the Franka Panda's drives
  bandwidth_hz: 300.0
reference:
  kind: prefiltered_step
  step: 0.0
disturbances:
  - {kind: ee_wrench, body: panda_hand, force: [0.0, 0.0, -120.0], start: 1.0, end: 4.0}
compensators: [none, daw, conditional, backcalc, clamp]
metrics:
  settling_band: 0.01
expect:
  none:
    peak_error_after_release: {joints: {panda_joint6: {min: 1.0}}}   # joint 6 winds up and swings (2.03, 2.17 rad)
    time_at_joint_limit: {min: 0.1}                       # every joint strikes a stop (0.19-0.85 s; perturbed 0.27-0.80)
  daw:
    time_at_joint_limit: {max: 0.0}                       # no joint reaches a stop
    peak_error_after_release: {max: 0.5}                  # every joint [rad]: at most 0.33 (joint 6); none 2.0-4.2
    J: {max: 1.0e-3}                                      # every joint [rad^2 s^3]: at most 5.1e-4 (joint 6); none 0.28-9.9
