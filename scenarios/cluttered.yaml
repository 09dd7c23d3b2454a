# A cluttered arena: seven box obstacles between the random start and the table. Wandering
# must avoid them from the range rays and bumper; the approach controller avoids them too.
name: cluttered
seed: 1
world:
  arena: {size: [7.0, 7.0]}
  robot: {start: random}
  table: {position: [2.6, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.2, 1.2], size: [0.5, 0.5, 0.5]}
    - {position: [-1.0, -0.4], size: [0.4, 0.8, 0.5]}
    - {position: [0.6, -1.9], size: [0.6, 0.4, 0.5], yaw_deg: 30}
    - {position: [-2.2, 1.9], size: [0.5, 0.5, 0.5]}
    - {position: [-2.4, -2.2], size: [0.8, 0.3, 0.5], yaw_deg: -20}
    - {position: [2.4, 2.3], size: [0.5, 0.5, 0.5]}
    - {position: [2.4, -2.4], size: [0.5, 0.5, 0.5]}
  distractors:
    - {position: [-2.8, 0.3], colour: blue}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 10
limits: {max_sim_seconds: 240}
