# Theorem 1 on a 7-DOF arm: a Panda steps every joint at once through a fast prefilter; the
# actuators saturate, there is no disturbance and no contact (d = 0), and the model equals the
# plant. The saturated loop with DAW then keeps exactly the unsaturated loop's controller state:
# J of eq. (12) is zero to round-off although M(q) varies along the motion.
name: panda_step
description: "Panda, all joints stepped at once through a fast prefilter: saturation with d = 0"
duration: 2.0
robot:
  name: panda
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
  effort_scale: 0.5            # half-strength actuators: joints 2, 4, 5, 6 saturate
plant:
  timestep: 0.001
  integrator: euler
  friction: {law: eq4, coulomb: 0.5, viscous: 0.2}
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
reference:
  kind: prefiltered_step
  step: [0.6, 0.4, -0.5, 0.5, 0.6, -0.4, 0.8]
  prefilter: {a1: 40.0, a0: 400.0}   # a double pole at -20 1/s: faster than the actuators allow
compensators: [none, daw]
metrics:
  settling_band: 0.01
