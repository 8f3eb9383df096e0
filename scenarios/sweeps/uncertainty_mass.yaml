# Model uncertainty, section 5.1: the plant's mass 6.67 kg stays, the controller's model mass is
# scaled by model.mass_scale = 1 / (1 + delta) for a plant delta = -50 % .. +50 % heavier than the
# model (2.0 .. 0.667). The gains are given at acceleration level (eq. 35's values), so they do
# not follow the model's mass. With M_model != M_plant the loop is not linearised exactly, and
# DAW's input M^-1 (u - sat(u)) uses the wrong mass.
#   dawr-mj sweep scenarios/sweeps/uncertainty_mass.yaml   (-> runs/uncertainty_mass/)
name: uncertainty_mass
description: "Sec. 5.1 with the plant's mass -50 % .. +50 % of the model's"
scenario: ../paper_position.yaml
set:
  controller.gains: {level: acceleration, kp: 149.925, kd: 74.9625, ki: 599.7}
compensators: [none, daw, conditional, backcalc, clamp]
grid:
  model.mass_scale: [2.0, 1.6667, 1.4286, 1.25, 1.1111, 1.0, 0.9091, 0.8333, 0.7692, 0.7143, 0.6667]
plot:
  x: model.mass_scale
  x_label: "model mass / plant mass (plant -50 % .. +50 % of the model)"
  metrics: [overshoot, peak_abs_xc, J]
