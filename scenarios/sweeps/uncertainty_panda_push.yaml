# Model uncertainty on an arm: the Panda push of scenarios/panda_push.yaml with the controller's
# model mass scaled by 0.67 .. 2.0 (the plant -50 % .. +50 % heavier than the model) and, as a
# second axis, the plant's Coulomb friction at 0.5 .. 1.5 times the model's 0.5 N m.
#   dawr-mj sweep scenarios/sweeps/uncertainty_panda_push.yaml   (-> runs/uncertainty_panda_push/)
name: uncertainty_panda_push
description: "Panda push with model mass and plant friction mismatched"
scenario: ../panda_push.yaml
set:
  controller.gains: {level: frequency, wn: 15.0}
  controller.friction_estimate: {coulomb: 0.5, viscous: 0.2}
compensators: [none, daw]
grid:
  model.mass_scale: [2.0, 1.3333, 1.0, 0.8, 0.6667]
  plant.friction.coulomb: [0.25, 0.5, 0.75]
plot:
  x: model.mass_scale
  x_label: "model mass / plant mass"
  metrics: [overshoot, J]
