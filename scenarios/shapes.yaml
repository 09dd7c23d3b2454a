# Things of the landmark's own colour that are not the landmark: a red sphere, a red cylinder
# and a red box standing on the floor, and near hues (orange, pink). On colour alone the
# nearest of them would win; the detector accepts the landmark on its outline (straight sides,
# edges at the plate's heights, standing on the table), so the approach heads for the plate.
name: shapes
seed: 5
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: random}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
  distractors:
    - {position: [-1.5, -2.0], colour: red, shape: sphere, size: [0.45, 0.45, 0.45]}
    - {position: [-2.0, 1.8], colour: red, shape: cylinder, size: [0.35, 0.35, 0.7]}
    - {position: [0.3, -2.3], colour: red, shape: box, size: [0.3, 0.3, 0.6]}
    - {position: [-2.4, -0.2], colour: [0.95, 0.55, 0.1], shape: cylinder}
    - {position: [1.9, 2.3], colour: [0.95, 0.4, 0.68], shape: sphere, size: [0.4, 0.4, 0.4]}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 10
limits: {max_sim_seconds: 180}
