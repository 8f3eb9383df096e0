# A scenario as a user wrote it from README: a UR5 holds a pose and the elbow takes 200 N m for
# 1 s, beyond its 150 N m effort limit, its 2 N m of friction and the at most 15.9 N m that gravity
# ever helps it: no pose holds the joint, which spins on for the whole window. The run warns.
name: ur5_elbow
description: "UR5 holding a pose, 200 N m on the elbow on [0.25, 1.25) s: beyond its 150 N m"
duration: 1.5
robot:
  name: ur5
  initial_q: [0.0, -1.2, 0.3, -1.57, 0.0, 0.0]
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 2.0, viscous: 1.0}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
reference:
  kind: prefiltered_step
  step: 0.0                    # hold the initial pose
disturbances:
  - {kind: joint_force, joint: elbow_joint, value: 200.0, start: 0.25, end: 1.25}
compensators: [none, daw]
