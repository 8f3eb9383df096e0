# Model uncertainty, section 5.1 with a LuGre plant (eqs. 2-3: bristle dynamics, Stribeck effect)
# while the controller compensates the static eq. (4) model with f_c = 25 N, sigma_2 = 48.54 N s/m.
# The axis is the plant's Coulomb level f_c from -50 % to +50 % of the model's.
#   dawr-mj sweep scenarios/sweeps/uncertainty_lugre.yaml   (-> runs/uncertainty_lugre/)
name: uncertainty_lugre
description: "Sec. 5.1 on a LuGre plant, Coulomb level -50 % .. +50 % of the model's eq. (4)"
scenario: ../paper_position.yaml
set:
  plant.friction: {law: lugre, coulomb: 25.0, viscous: 48.54, stiction: 30.0, stribeck_velocity: 0.01,
                   bristle_stiffness: 1.0e4, bristle_damping: 100.0}
  controller.friction_estimate: {coulomb: 25.0, viscous: 48.54}
compensators: [none, daw, conditional, backcalc, clamp]
grid:
  plant.friction.coulomb: {start: 12.5, stop: 37.5, num: 11}
plot:
  x: plant.friction.coulomb
  relative_to: 25.0
  x_label: "LuGre plant's Coulomb level vs the model's [%]"
  metrics: [overshoot, peak_abs_xc, J]
