# The lecture's scene with clutter on the table beside and behind the can: two pillars at the
# front corners, a cylinder and a wall behind. The arm's straight paths are blocked, so the
# grasp planner (IK + RRT-Connect) must plan round what its wrist camera saw.
# bench/bench_grasp.py (--layout blocking, its default) re-places this clutter around each
# episode's can: clutter[0] (the 24 cm pillar) in front of the can, 2-7 cm clear of it, the
# others beside and behind (tasks.arm.blocking_layout).
name: clutter
seed: 0
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: random}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  can: {offset: random}
  clutter:
    - {offset: [0.04, 0.12], size: [0.05, 0.05, 0.24], shape: box}
    - {offset: [0.06, -0.13], size: [0.06, 0.06, 0.26], shape: cylinder}
    - {offset: [0.30, -0.15], size: [0.08, 0.08, 0.25], shape: cylinder}
    - {offset: [0.36, 0.05], size: [0.05, 0.30, 0.28], shape: box}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 10
limits: {max_sim_seconds: 180}
