# "Put the mug on the shelf": a Panda on its pedestal, a table in front of it, a shelf block
# standing on the table's left half, a mug (an upright cylinder, the `placeable` kind) on
# its right half and a bottle behind it (the tree picks the object nearest the robot).  The
# seed draws the mug's and the bottle's radius, height and place, and the shelf's place and
# height.  The mug's target (evaluator only) is the centre of the shelf's top; skills
# never see it: they find the mug and the shelf's top surface in the depth image.
world: shelf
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
    name: mug
    radius: {nominal: 0.030, range: 0.004}     # m: 5.2-6.8 cm across (the hand opens 8 cm)
    height: {nominal: 0.10, range: 0.015}
    mass: 0.25
    pose:
      position: [{nominal: 0.56, range: 0.04}, {nominal: -0.18, range: 0.05}, 0.55]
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
