# Model uncertainty, section 5.1: the plant's Coulomb friction f_c from -50 % to +50 % of the
# model's 25 N, while the controller keeps compensating the model's eq. (4) friction
# (f_c = 25 N, sigma_2 = 48.54 N s/m). With a mismatch the friction is no longer cancelled, so
# Theorem 1 no longer makes J zero: the study shows how much of DAW's benefit survives.
#   dawr-mj sweep scenarios/sweeps/uncertainty_position.yaml   (-> runs/uncertainty_position/)
name: uncertainty_position
description: "Sec. 5.1 with plant Coulomb friction -50 % .. +50 % of the model's 25 N"
scenario: ../paper_position.yaml
set:
  controller.friction_estimate: {coulomb: 25.0, viscous: 48.54}   # the model's, held fixed
compensators: [none, daw]
grid:
  plant.friction.coulomb: {start: 12.5, stop: 37.5, num: 11}     # 10 % steps
plot:
  x: plant.friction.coulomb
  relative_to: 25.0
  x_label: "plant Coulomb friction vs the model's [%]"
  metrics: [overshoot, peak_abs_xc, J]
