# panda_push on an arm with hard stops: MuJoCo enforces the URDF's joint ranges (plant.joint_limits).
# Without compensation the wound-up integrator swings joint 6 from its pose at 2.0 rad towards
# 3.94 rad, past its upper stop at 3.7525 rad (on the arm without stops: 0.087 s beyond it). Here
# it strikes the stop at 10.8 rad/s at t = 4.15 s, MuJoCo's soft stop lets it 0.071 rad past
# (about v x 0.02 s / e: the constraint's time constant, critically damped) and throws it back;
# it is past the stop for 0.063 s, and its overshoot is 1.82 rad instead of 1.94 (J 0.243, 0.242
# without stops). With DAW joint 6 swings 0.055 rad past the pose and no joint reaches a stop: its run, and
# the twin's, are the same to the bit as on the arm without stops (J 4.3e-4).
#
# What the stop does not show here: a stop is a force that the controller's model does not know
# and that no law reading the actuator's excess u - sat(u) sees. The stop is struck after the
# release, while the controller pulls joint 6 back (-10.0 <= u_6 <= -0.1 N m, nothing clamps), so
# it is a consequence of the windup, not a cause. An integrator that winds up against a stop
# holding the joint short of its reference is invisible to DAW until the actuator clamps; with an
# actuator that never clamps DAW's run is the uncompensated one (tests/plant/test_joint_stops.py, on
# the slider).
name: panda_push_stops
description: "panda_push with the URDF's joint ranges enforced: joint 6 strikes its stop without AW"
duration: 7.0
robot:
  name: panda                  # fingers locked closed (registered default)
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
  joint_limits: true           # MuJoCo's limit constraints at the URDF's ranges (margin 0)
controller:
  output: position
  gains: {level: frequency, wn: 15.0}   # triple pole at -15 rad/s per joint
reference:
  kind: prefiltered_step
  step: 0.0                    # hold the initial pose
disturbances:
  - {kind: ee_wrench, body: panda_hand, force: [0.0, 0.0, -120.0], start: 1.0, end: 4.0}
compensators: [none, daw]
metrics:
  settling_band: 0.01          # 0.01 rad
expect:
  none:
    time_at_joint_limit: {joints: {panda_joint6: {min: 0.05}}}   # joint 6 strikes its stop
    overshoot: {joints: {panda_joint6: {min: 1.0}}}               # and still swings far past the pose
  daw:
    time_at_joint_limit: {max: 0.0}                         # no joint reaches a stop
    overshoot: {relative_to: none, max_ratio: 0.5}          # every joint's overshoot at least halved
    peak_error_after_release: {relative_to: none, max_ratio: 0.5}
    J: {relative_to: none, max_ratio: 0.01}                 # Remark 1: bounded, much smaller
  unsaturated:
    time_at_joint_limit: {max: 0.0}                         # the twin never reaches a stop either
