# "Put the box on the shelf": worlds/shelf.yaml with a packet (a box, the `placeable` kind's
# `shape: box`) where the mug stands: a narrow, upright box turned by a seeded yaw, its faces
# printed.  The seed draws the box's footprint, height, place and yaw, the shelf's place and
# height and the bottle's.  The box's target (evaluator only) is the centre of the shelf's
# top; skills find the box and the shelf's top in the depth image.
world: shelf_box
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
    pose: {position: [0.68, 0.0, 0.275]}
  - kind: primitive
    name: shelf
    shape: {box: [0.26, 0.30, 0.20], colour: [0.35, 0.45, 0.60, 1]}
    pose:
      position: [{nominal: 0.62, range: 0.03}, {nominal: 0.27, range: 0.03},
                 {nominal: 0.64, range: 0.02}]
      yaw_deg: {nominal: 0.0, range: 8.0}
  - kind: placeable
    name: bottle
    radius: {nominal: 0.026, range: 0.003}
    height: {nominal: 0.20, range: 0.02}
    colour: [0.2, 0.6, 0.3, 1.0]
    mass: 0.4
    pose:
      position: [{nominal: 0.76, range: 0.03}, {nominal: -0.04, range: 0.04}, 0.55]
    settle_s: 0.2
  - kind: placeable
    name: box
    shape: box
    size: [{nominal: 0.10, range: 0.02}, {nominal: 0.055, range: 0.01}]   # m: its narrow side
    height: {nominal: 0.13, range: 0.02}                                   # fits the hand (8 cm)
    texture_seed: 11
    mass: 0.2
    pose:
      position: [{nominal: 0.56, range: 0.04}, {nominal: -0.18, range: 0.05}, 0.55]
      yaw_deg: {nominal: 0.0, range: 30.0}
    target_on: shelf
    settle_s: 0.3
  - kind: camera
    name: head
    width: 640
    height: 480
    position: [1.30, -0.45, 1.45]
    look_at: [0.60, 0.05, 0.62]
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
