# The lecture's scene, approached by the modular actor-critic (Muse & Wermter 2009) through a
# pan/tilt camera on the short robot (an Aibo's camera in its nose, about 0.25 m up, looking up at the landmark).
# The same shipped weights (hybrid_nav/checkpoints/mac_approach.npz) drive both platforms:
#   hybrid-nav eval approach --controller mac --scenario scenarios/mac_aibo.yaml
#   hybrid-nav run scenarios/mac_aibo.yaml
# The omni camera still finds the landmark for the tree (wander, at table); the approach leaf
# sees through the pan/tilt camera. height_m must lie in the platform's range
# (peoplebot 0.8-1.5 m, aibo 0.15-0.4 m).
name: mac_aibo
seed: 0
world:
  arena: {size: [6.0, 6.0]}
  robot:
    start: random
    camera: {kind: pan_tilt, platform: aibo, height_m: 0.25}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
  distractors:
    - {position: [-1.5, -2.0], colour: blue}
    - {position: [-2.0, 1.8], colour: green}
tree: lecture
controllers: {approach: mac, dock: scripted, grasp: ik}
episodes: 10
limits: {max_sim_seconds: 180}
