# worlds/cabinet_mug.yaml mirrored: the cabinet's door hinged on the robot's right (-y), the
# side table (the mug's target) on its left, the cabinet and the mug 5 cm to the right of
# the middle, the camera's `table` view from the left.  Everything else as there.
world: cabinet_mug_mirrored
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
    name: counter
    shape: {box: [0.50, 0.70, 0.55], colour: [0.75, 0.72, 0.66, 1]}
    pose: {position: [0.81, -0.05, 0.275]}      # top at 0.55 m, its front 10 cm before the cabinet
  - kind: articulated
    name: cabinet
    base:
      position: [{nominal: 0.66, range: 0.02}, {nominal: -0.05, range: 0.03}, 0.55]
      yaw_deg: {nominal: 0.0, range: 6.0}
    mirror: true
    body:                                  # plinth and floor, sides, back, top
      - {box: [0.32, 0.40, 0.06], at: [0.16, 0.0, 0.03], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.32, 0.02, 0.40], at: [0.16, 0.19, 0.20], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.32, 0.02, 0.40], at: [0.16, -0.19, 0.20], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.02, 0.40, 0.40], at: [0.31, 0.0, 0.20], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.32, 0.40, 0.02], at: [0.16, 0.0, 0.39], colour: [0.85, 0.85, 0.80, 1]}
    parts:
      - name: door
        joint: revolute
        origin: [0.0, 0.20, 0.01]          # the hinge: the door's left edge, its back face
        axis: [0.0, 0.0, -1.0]             # positive = opening toward the robot
        limits: [0, 110]                   # deg
        damping: 0.03                      # N m s/rad
        friction: {nominal: 0.15, range: 0.1}   # N m the hinge resists with
        mass: 1.2
        shapes:
          - {box: [0.02, 0.40, 0.38], at: [-0.01, -0.20, 0.19], colour: [0.45, 0.55, 0.62, 1]}
        handles:
          - {name: pull, type: {one_of: [bar, knob]}, along: z, at: [-0.02, -0.36, 0.19],
             length: {nominal: 0.12, range: 0.02}, radius: {nominal: 0.011, range: 0.001},
             standoff: {nominal: 0.045, range: 0.005}}
  - kind: primitive
    name: side_table
    shape: {box: [0.30, 0.30, 0.45], colour: [0.62, 0.48, 0.33, 1]}
    pose:
      position: [{nominal: 0.45, range: 0.03}, {nominal: 0.50, range: 0.03}, 0.225]
  - kind: placeable
    name: mug
    radius: {nominal: 0.030, range: 0.004}     # m: 5.2-6.8 cm across (the hand opens 8 cm)
    height: {nominal: 0.10, range: 0.01}
    mass: 0.25
    pose:
      position: [{nominal: 0.74, range: 0.015}, {nominal: -0.05, range: 0.03}, 0.612]
    target_on: side_table
    settle_s: 0.3
  - kind: camera
    name: head
    width: 640
    height: 480
    position: [0.0, 0.55, 1.45]            # beside the arm's shoulder
    look_at: [0.74, 0.0, 0.65]
    views:                                 # followPart looks from the side the door faces
      left: {position: [0.0, 0.55, 1.45], look_at: [0.74, 0.0, 0.65]}
      right: {position: [0.0, -0.55, 1.45], look_at: [0.74, 0.0, 0.65]}
      table: {position: [0.0, 0.55, 1.45], look_at: [0.50, 0.40, 0.50]}
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
skill_params:                 # the pull takes the door part of the way, the push the rest
  isGraspPossible.part: {lookahead_revolute_deg: 25.0}
  isPickPossible: {withdraw_m: 0.15}   # the mug is drawn out of the cabinet after the lift
