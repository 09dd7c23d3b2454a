# The landmark starts out of sight: the robot stands beside the table, behind the landmark's
# hood (the plate is visible only from the table's front half-plane), so the lecture's loop
# begins with Phase I, wandering, until the landmark comes into view.
name: out_of_sight
seed: 3
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: [2.3, -2.2, 90.0]}       # x, y, yaw in degrees: beside the table, facing it
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
    - {position: [2.3, 1.9], size: [0.6, 0.6, 0.5]}
  distractors:
    - {position: [-1.5, -2.0], colour: blue}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 5
limits: {max_sim_seconds: 240}
