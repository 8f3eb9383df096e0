# A study of section 5.1 over what condition (11) trades: the plant's Coulomb friction f_c, the
# actuator's limit u_max, and the model's mass against the plant's. 10 x 25 x 40 = 10,000 points,
# none and daw with the twin; the 98 N push of 1 s <= t < 4 s is the paper's. Condition (11) holds
# where 98 N + f_c > u_max (the slider has no gravity): the actuator cannot hold the carriage
# during the push. Every point's condition is in the table (column condition_11).
# The controller keeps the model's eq. (4) estimate (f_c = 25 N, sigma_2 = 48.54 N s/m) and the
# paper's gains at acceleration level (K / 6.67 kg), so a mass error does not move the gains.
# The points that differ only in these fields are rows of one simulation (a chunk of 64 points is
# one batch): on 2 workers of a 2-core machine the whole study takes minutes.
#   dawr-mj sweep scenarios/sweeps/study_position.yaml --executor ray --workers 2
name: study_position
description: "Sec. 5.1 over plant Coulomb friction x effort limit x model mass (10,000 points)"
scenario: ../paper_position.yaml
set:
  controller.gains: {level: acceleration, kp: 149.925, kd: 74.9625, ki: 599.7}
  controller.friction_estimate: {coulomb: 25.0, viscous: 48.54}
compensators: [none, daw]
grid:
  model.mass_scale: {start: 0.5, stop: 2.0, num: 10}
  plant.friction.coulomb: {start: 0.0, stop: 60.0, num: 25}
  robot.effort_limit: {start: 60.0, stop: 216.0, num: 40}
plot:
  kind: map
  x: plant.friction.coulomb
  y: robot.effort_limit
  facet: model.mass_scale
  facet_values: [0.5, 1.0, 2.0]
  compensator: daw
  metrics: [overshoot/none, tracking_deviation]
  x_label: "plant Coulomb friction f_c [N]"
  y_label: "effort limit u_max [N]"
  facet_label: "model mass / plant mass"
