# The lecture's scene with the learned leaves: the place-cell actor-critic approaches, SARSA
# docks (both from the checkpoints shipped in hybrid_nav/checkpoints/), the classical ik grasps.
# To keep learning while the tree runs and get the updated checkpoint in --out:
#   approach: {name: actor_critic, learning: true}
# or start from your own training run:
#   approach: {name: actor_critic, checkpoint: ../out/ac/checkpoint.npz}   # relative to this file
name: learned
seed: 0
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: random}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
  distractors:
    - {position: [-1.5, -2.0], colour: blue}
    - {position: [-2.0, 1.8], colour: green}
tree: lecture
controllers: {approach: actor_critic, dock: sarsa, grasp: ik}
episodes: 10
limits: {max_sim_seconds: 180}
