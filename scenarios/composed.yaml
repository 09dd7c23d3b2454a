# The lecture's loop composed in YAML from library behaviours, without code: the same control
# flow as the built-in `lecture` tree, with a retreat at the end.
name: composed
seed: 5
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: random}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
tree:
  sequence:
    name: fetch the can
    memory: true
    children:
      - timeout:
          name: reach the table
          seconds: 150
          failure: APPROACH_TIMEOUT
          child:
            sequence:
              name: while not at table
              memory: false                 # reactive: re-check from the top every tick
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
      - retreat: {distance_m: 0.3}
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 3
limits: {max_sim_seconds: 180}
