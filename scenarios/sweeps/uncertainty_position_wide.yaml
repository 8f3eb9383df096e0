# Model uncertainty, section 5.1, over a wide range: the plant's Coulomb friction f_c from
# -100 % (none) to +200 % (75 N) of the model's 25 N, in 10 % steps; the controller keeps
# compensating the model's eq. (4) friction. Finds where DAW stops helping: far above the model's
# friction the uncompensated part holds the slider against the disturbance, the integrator of
# the plain loop winds up less, and the loop without compensator catches up.
name: uncertainty_position_wide
description: "Sec. 5.1 with plant Coulomb friction -100 % .. +200 % of the model's 25 N"
scenario: ../paper_position.yaml
set:
  controller.friction_estimate: {coulomb: 25.0, viscous: 48.54}   # the model's, held fixed
compensators: [none, daw]
grid:
  plant.friction.coulomb: {start: 0.0, stop: 75.0, num: 31}      # 10 % steps
plot:
  x: plant.friction.coulomb
  relative_to: 25.0
  x_label: "plant Coulomb friction vs the model's [%]"
  metrics: [overshoot, iae, J]
