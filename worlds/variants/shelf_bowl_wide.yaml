# A variant of worlds/shelf_bowl.yaml written only in YAML, wider than the bowl pick was
# tuned on: rims 10-17 cm across, 3.5-7.5 cm tall, placed +-7 cm (the shipped world: 11.4-14.6
# cm, 4.7-6.3 cm, +-4 cm).  Then as the shipped world --
# "Put the bowl on the shelf": worlds/shelf.yaml with an open bowl (the `placeable` kind,
# `shape: bowl`: 11-15 cm across, wider than the hand opens) where the mug stood, the bottle
# behind it.  The seed draws the bowl's rim radius, height and place, the bottle's, and the
# shelf's place and height.  The bowl's target (evaluator only) is the centre of the shelf's
# top; skills never see it: they find the bowl and the shelf's top in the depth image.
world: shelf_bowl_wide
backend: pybullet
physics: {rate_hz: 240, gravity: -9.81}
entities:
  - kind: robot
    name: arm
    description: franka_panda
    mount: {pedestal: {size: [0.3, 0.3, 0.6]}}
    base: {position: [0.0, 0.0, 0.6], yaw_deg: 0.0}
    named_configs:
      home: [0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785]
  - kind: primitive
    name: table
    shape: {box: [0.6, 1.0, 0.55], colour: [0.62, 0.48, 0.33, 1]}
    pose: {position: [0.68, 0.0, 0.275]}        # top at 0.55 m, front edge 0.38 m ahead
  - kind: primitive
    name: shelf
    shape: {box: [0.26, 0.30, 0.20], colour: [0.35, 0.45, 0.60, 1]}
    pose:
      position: [{nominal: 0.62, range: 0.03}, {nominal: 0.27, range: 0.03},
                 {nominal: 0.64, range: 0.02}]   # top 0.72-0.76 m (it sinks into the table)
      yaw_deg: {nominal: 0.0, range: 8.0}
  - kind: placeable
    name: bottle                               # stands behind the mug, nearer the shelf: the
    radius: {nominal: 0.026, range: 0.003}     # arm must not knock it over (the mug's
    height: {nominal: 0.20, range: 0.02}       # knocked_over measure watches it)
    colour: [0.2, 0.6, 0.3, 1.0]
    mass: 0.4
    pose:
      position: [{nominal: 0.76, range: 0.03}, {nominal: -0.04, range: 0.04}, 0.55]
    settle_s: 0.2
  - kind: placeable
    name: bowl
    shape: bowl
    radius: {nominal: 0.067, range: 0.017}     # m, the rim: 11.4-14.6 cm across
    height: {nominal: 0.055, range: 0.02}
    mass: 0.25
    colour: [0.9, 0.85, 0.7, 1.0]
    pose:
      position: [{nominal: 0.56, range: 0.07}, {nominal: -0.20, range: 0.07}, 0.55]
    target_on: shelf
    settle_s: 0.3
  - kind: camera
    name: head
    width: 640
    height: 480
    position: [1.30, -0.45, 1.45]      # across the table, facing the robot: the arm stays
    look_at: [0.60, 0.05, 0.62]        # behind what it handles
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
