# panda_push with a model that is wrong on purpose: the controller's Pinocchio model is 20 %
# heavier than the arm (every link's mass and inertia), and the joints have LuGre friction
# (eqs. 2-3, with a stiction bump) while the controller cancels only eq. (4)'s f_c and sigma_2.
# Neither M, C, G nor the friction cancel exactly, so J is no longer zero (Remark 1), but the
# compensator keeps its benefit.
name: panda_push_uncertain
description: "panda_push with a 20 % heavier model and LuGre friction the controller estimates by eq. (4)"
duration: 7.0
robot:
  name: panda
  initial_q: [0.0, -0.3, 0.0, -2.2, 0.0, 2.0, 0.8]
plant:
  timestep: 0.001
  integrator: euler
  friction:
    law: lugre
    coulomb: 0.5               # f_c [N m], also the controller's estimate
    viscous: 0.2               # sigma_2 [N m s/rad], also the controller's estimate
    stiction: 0.8              # f_s [N m]: the controller does not know of it
    stribeck_velocity: 0.02    # [rad/s]
    bristle_stiffness: 300.0   # sigma_0 [N m/rad]: resolved by the 1 ms step on every joint
    bristle_damping: 1.0       # sigma_1 [N m s/rad]
controller:
  output: position
  gains: {level: frequency, wn: 15.0}
reference:
  kind: prefiltered_step
  step: 0.0
disturbances:
  - {kind: ee_wrench, body: panda_hand, force: [0.0, 0.0, -120.0], start: 1.0, end: 4.0}
compensators: [none, daw]
model:
  mass_scale: 1.2              # the controller's model; parity is checked on the unperturbed one
metrics:
  settling_band: 0.01
expect:
  daw:
    overshoot: {relative_to: none, max_ratio: 0.5}        # still halved with a 20 % heavier model
    peak_error_after_release: {relative_to: none, max_ratio: 0.5}   # two-sided: no joint runs away
    J: {relative_to: none, max_ratio: 0.01}
