# The example plugin's scenario: find the table, dock with the plugin's `gentle` controller,
# back off with the plugin's `back_off_odometry` behaviour; success is the plugin's `parked`.
# With hn-example-plugin installed its entry points name everything; from a checkout, add
# `--plugin hn_example --plugin hn_example.success` (with examples/plugin on PYTHONPATH).
name: plugin_example
seed: 0
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: [0.0, 0.0, 0.0]}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
tree:
  sequence:
    name: dock then park
    children:
      - timeout:
          seconds: 120
          failure: APPROACH_TIMEOUT
          child:
            sequence:
              name: reach table
              memory: false
              children:
                - take_omni_picture
                - selector:
                    name: at table or go there
                    children:
                      - at_table
                      - sequence:
                          name: approach while in sight
                          memory: false
                          children: [landmark_in_sight, approach]
                      - wander
      - phase2_align
      - dock
      - back_off_odometry: {distance_m: 0.4, speed: 0.3}
controllers: {approach: scripted, dock: {name: gentle, slow_within_m: 0.3}}
success: {parked: {min_gap_m: 0.2, max_gap_m: 0.8}}
episodes: 1
limits: {max_sim_seconds: 150}
