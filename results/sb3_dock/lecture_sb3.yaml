name: lecture
seed: 700
world:
  arena:
    size:
    - 6.0
    - 6.0
  robot:
    start: random
  table:
    position:
    - 2.0
    - 0.0
    yaw_deg: 0
  landmark:
    colour: red
  obstacles:
  - position:
    - 0.5
    - 1.0
    size:
    - 0.4
    - 0.4
    - 0.5
  distractors:
  - position:
    - -1.5
    - -2.0
    colour: blue
  - position:
    - -2.0
    - 1.8
    colour: green
tree: lecture
controllers:
  approach: scripted
  dock:
    name: sb3
    path: /work/wt/h3/results/sb3_dock/ppo_dock.zip
    algo: PPO
  grasp: ik
episodes: 20
limits:
  max_sim_seconds: 180
