# The loop `dawr-mj bench` times: a 7-DOF Panda making a fast move on actuators scaled to 30 %
# of the URDF's limits, so that the joints saturate for a good part of the run (DAW then needs
# its M^-1 (u - sat(u)) solve). No push and no contact: d = 0, so Theorem 1 holds exactly too.
name: bench_panda
description: "Panda, fast 7-joint move on 30 % torque limits: saturating, no disturbance"
duration: 2.0
robot:
  name: panda
  effort_scale: 0.3
  initial_q: [0.0, -0.5, 0.0, -2.0, 0.0, 1.5, 0.8]
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
reference:
  kind: minimum_jerk
  moves:
    - {to: [0.6, 0.4, -0.5, -1.4, 0.4, 2.0, 0.2], start: 0.1, duration: 0.5}
compensators: [none, daw]
metrics:
  release_time: 0.6            # the end of the move
  settling_band: 0.01
