# Many coloured objects that are not the landmark, two of them close in hue (magenta, yellow):
# the colour threshold must pick the red landmark plate and ignore the rest.
name: distractors
seed: 2
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: random}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [-0.5, 1.2], size: [0.4, 0.4, 0.5]}
  distractors:
    - {position: [-1.5, -2.0], colour: blue}
    - {position: [-2.0, 1.8], colour: green}
    - {position: [0.3, -2.3], colour: magenta}
    - {position: [-2.4, -0.2], colour: yellow}
    - {position: [1.9, 2.3], colour: cyan}
    - {position: [1.9, -2.3], colour: magenta}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 10
limits: {max_sim_seconds: 180}
