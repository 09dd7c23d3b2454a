# A false-positive dock that Phase IV must catch: the first dock reports success while the
# base is still 25 cm from the table face (as a bumper tripped by something else would). The
# sensor check measures the gap, face angle and landmark bearing itself, rejects the pose,
# backs off (pose correction) and hands control back to Phase III, which docks properly.
name: false_positive
seed: 4
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: random}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
tree:
  lecture:
    dock_attempts: 3
    dock: {early_success_distance_m: 0.25, early_success_attempts: 1}
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 5
limits: {max_sim_seconds: 180}
