# Model uncertainty, section 5.1, both friction parameters at once: 32 plants whose Coulomb and
# viscous friction are drawn uniformly within -50 % .. +50 % of the model's (25 N,
# 48.54 N s/m); the controller compensates the model's values. Seeded: the same 32 plants on
# every machine.
name: uncertainty_position_random
description: "Sec. 5.1, plant friction f_c and sigma_2 uniform in -50 % .. +50 % of the model's"
scenario: ../paper_position.yaml
set:
  controller.friction_estimate: {coulomb: 25.0, viscous: 48.54}
compensators: [none, daw]
random:
  seed: 20260518
  n: 32
  uniform:
    plant.friction.coulomb: [12.5, 37.5]
    plant.friction.viscous: [24.27, 72.81]
plot:
  x: plant.friction.coulomb
  relative_to: 25.0
  x_label: "plant Coulomb friction vs the model's [%] (viscous varies too)"
  metrics: [overshoot, J]
