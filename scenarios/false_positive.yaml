# A false-positive dock that Phase IV must catch. The first dock reports success while the base
# is still 25 cm from the face it docked at (as a bumper tripped by something else would). The
# sensor check measures the gap (bumper on the table, or the face within 6 cm), the face angle
# from the range rays and the landmark bearing in the forward camera itself, rejects the pose
# (SENSOR_CHECK_FAILED), backs off (pose correction) and hands control back to Phase III,
# which docks properly.
#
# The decoy beside the table is a table-grey block, lower than the table and without a
# landmark: a look-alike docking station in the range rays, which the robot passes close by on
# its way in. (A decoy placed where the dock actually ends against it also blocks the way to
# the table, so that no retry can succeed with the scripted controllers; hence the
# early-success report above makes the false positive, and the decoy adds clutter at the dock.)
name: false_positive
seed: 4
world:
  arena: {size: [6.0, 6.0]}
  robot: {start: random}
  table: {position: [2.0, 0.0], yaw_deg: 0}
  landmark: {colour: red}
  obstacles:
    - {position: [0.5, 1.0], size: [0.4, 0.4, 0.5]}
  decoys:
    - {position: [1.25, 0.75], yaw_deg: 20}
tree:
  lecture:
    dock_attempts: 3
    dock: {early_success_distance_m: 0.25, early_success_attempts: 1}
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 5
limits: {max_sim_seconds: 180}
