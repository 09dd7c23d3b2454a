# Fetch the can, then come back: the robot remembers its start (remember_home: a forward-camera
# snapshot), runs the lecture's loop (approach, dock, check, grasp, lift), backs off the table
# past its start and drives home with the homing learner (seed 002, checkpoint
# homing_homing.npz), which was trained in this world (Homing-v0's default) with its home at
# this start pose. The walls carry 40 seeded coloured posters (arena.posters): visual structure
# that makes the forward camera's colour histogram depend on where the robot stands.
name: homing
seed: 3
world:
  arena: {size: [6.0, 6.0], wall_height: 1.2, posters: {count: 40, seed: 2, height_m: [0.3, 1.0]},
          rugs: {count: 30, seed: 3, width_m: [0.3, 0.9], height_m: [0.3, 0.9]}}
  robot: {start: [0.6, -0.6, 0], base: planar}
  table: {position: [2.0, -0.6], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
  distractors:
    - {position: [-1.5, -2.0], colour: blue}
    - {position: [-2.0, 1.8], colour: green}
tree:
  sequence:
    name: fetch the can and come home
    memory: true
    children:
      - remember_home
      - timeout:
          name: reach the table
          seconds: 150
          failure: APPROACH_TIMEOUT
          child:
            sequence:
              name: while not at table
              memory: false
              children:
                - take_omni_picture
                - selector:
                    memory: false
                    children:
                      - at_table: {max_range_m: 1.6}
                      - sequence:
                          memory: false
                          children: [landmark_in_sight, approach]
                      - wander: {speed: 0.5, max_seconds: 120}
      - retry:
          attempts: 3
          child:
            sequence:
              children:
                - dock: {timeout_s: 40}
                - sensor_check: {max_face_angle_deg: 5}
      - grasp
      - verify_lift: {hold_s: 1.0}
      - retreat: {distance_m: 1.6}
      - home: {max_steps: 300}
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 1
limits: {max_sim_seconds: 400}
