# The lecture's example scene: a red landmark on the table, one obstacle, two distractors.
name: lecture
seed: 0
world:
  arena: {size: [6.0, 6.0]}            # metres, walls all round, origin at the centre
  robot: {start: random}               # or [x, y, yaw_deg]
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
  distractors:                         # coloured objects that are not the landmark
    - {position: [-1.5, -2.0], colour: blue}
    - {position: [-2.0, 1.8], colour: green}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 10
limits: {max_sim_seconds: 180}
