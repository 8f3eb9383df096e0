# The Panda push (scenarios/panda_push.yaml) over the drives' strength, the model's masses and the
# joints' Coulomb friction: 9 x 5 x 3 = 135 points, none and daw with the twin. The 120 N push on
# the hand needs about 14 N m at joint 6 against its 12 N m limit: condition (11) holds at the
# URDF's limits and fails once the limits are scaled up enough (column condition_11 of the table).
#   dawr-mj sweep scenarios/sweeps/study_panda_push.yaml --executor ray --workers 2
name: study_panda_push
description: "Panda push over effort scale x model mass x joint Coulomb friction (135 points)"
scenario: ../panda_push.yaml
compensators: [none, daw]
grid:
  model.mass_scale: [0.8, 0.9, 1.0, 1.1, 1.25]
  plant.friction.coulomb: [0.25, 0.5, 1.0]
  robot.effort_scale: {start: 0.6, stop: 1.8, num: 9}
plot:
  kind: map
  x: robot.effort_scale
  y: model.mass_scale
  facet: plant.friction.coulomb
  compensator: daw
  metrics: [overshoot.panda_joint6/none, tracking_deviation.panda_joint6]
  x_label: "effort limits / the URDF's"
  y_label: "model mass / plant mass"
  facet_label: "joint Coulomb friction [N m]"
