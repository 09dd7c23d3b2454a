# A false positive made by the world: a look-alike docking station. The decoy on the left is a
# table-grey block 15 cm lower than the table, carrying a plate of the landmark's own colour,
# size and outline in the same hood. By colour and outline the omni camera cannot tell the two
# apart, and a robot that sees the decoy's plate first approaches it.
#
# Its own sensors tell them apart by the plate's height above the floor: the range rays give
# the distance to the face below the plate, a camera the plate's elevation, and together they
# put the plate's centre 0.50 m above the floor where the station's design says 0.65 m. Within
# the rays' 2 m the omni camera does this from afar: the look-alike is remembered before any
# docking (the omni detector ignores it from then on) and the approach turns to the real
# table. Docked at one anyway, Phase IV's check does it with the forward camera: it rejects the
# pose (SENSOR_CHECK_FAILED), remembers the look-alike, backs off and hands control back to the
# approach. No grasp is attempted at the decoy.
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
    - {position: [-2.0, -1.2], yaw_deg: 180, landmark: true}
tree: lecture
controllers: {approach: scripted, dock: scripted, grasp: ik}
episodes: 5
limits: {max_sim_seconds: 180}
