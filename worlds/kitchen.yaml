# A kitchen corner for primitive plans (`adl-exec run --plan`, the affordance seed's Fig. 7):
# a two-drawer chest ahead of the robot, a little to its right (worlds/drawer.yaml's
# chest), and on the left a table with a mug, a bottle and a shelf (worlds/shelf.yaml's).  One
# head camera behind the robot's shoulder sees the chest's front and the table top.  Not here
# yet: a cabinet and a bowl (the pick skill takes upright cylinders).
world: kitchen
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
  - kind: articulated
    name: chest
    base:                                  # on the robot's right, its front turned to it
      position: [{nominal: 0.82, range: 0.03}, {nominal: -0.22, range: 0.03}, 0.0]
      yaw_deg: {nominal: -8.0, range: 5.0}
    scale: {nominal: 1.0, range: 0.06}
    body:                                  # the carcass: sides, back, top, plinth, divider
      - {box: [0.45, 0.02, 0.80], at: [0.225, 0.24, 0.40], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.45, 0.02, 0.80], at: [0.225, -0.24, 0.40], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.02, 0.46, 0.80], at: [0.44, 0.0, 0.40], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.45, 0.46, 0.02], at: [0.225, 0.0, 0.79], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.45, 0.46, 0.10], at: [0.225, 0.0, 0.05], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.45, 0.46, 0.02], at: [0.225, 0.0, 0.445], colour: [0.55, 0.40, 0.28, 1]}
    parts:
      - name: top_drawer
        joint: prismatic
        origin: [0.0, 0.0, 0.46]           # front-face plane, on the drawer's runners
        axis: [-1.0, 0.0, 0.0]             # positive = pulled out, toward the robot
        limits: [0.0, 0.35]                # m of travel (scaled with the chest)
        damping: 2.0                       # N s/m
        friction: {nominal: 3.0, range: 1.5}   # N the runners resist with
        mass: 2.0
        shapes:
          - {box: [0.02, 0.45, 0.31], at: [0.01, 0.0, 0.16], colour: [0.70, 0.55, 0.38, 1]}
          - {box: [0.40, 0.42, 0.01], at: [0.22, 0.0, 0.006]}
          - {box: [0.40, 0.01, 0.12], at: [0.22, 0.205, 0.065]}
          - {box: [0.40, 0.01, 0.12], at: [0.22, -0.205, 0.065]}
          - {box: [0.01, 0.42, 0.12], at: [0.415, 0.0, 0.065]}
        handles:
          - {name: top_pull, type: {one_of: [bar, knob]}, along: y, at: [0.0, 0.0, 0.16],
             length: {nominal: 0.12, range: 0.03}, radius: {nominal: 0.012, range: 0.003},
             standoff: {nominal: 0.045, range: 0.005}}
      - name: bottom_drawer
        joint: prismatic
        origin: [0.0, 0.0, 0.105]
        axis: [-1.0, 0.0, 0.0]
        limits: [0.0, 0.35]
        damping: 2.0
        friction: {nominal: 3.0, range: 1.5}
        mass: 2.0
        shapes:
          - {box: [0.02, 0.45, 0.32], at: [0.01, 0.0, 0.16], colour: [0.70, 0.55, 0.38, 1]}
          - {box: [0.40, 0.42, 0.01], at: [0.22, 0.0, 0.006]}
          - {box: [0.40, 0.01, 0.12], at: [0.22, 0.205, 0.065]}
          - {box: [0.40, 0.01, 0.12], at: [0.22, -0.205, 0.065]}
          - {box: [0.01, 0.42, 0.12], at: [0.415, 0.0, 0.065]}
        handles:
          - {name: bottom_pull, type: {one_of: [bar, knob]}, along: y, at: [0.0, 0.0, 0.20],
             length: {nominal: 0.12, range: 0.03}, radius: {nominal: 0.012, range: 0.003},
             standoff: {nominal: 0.045, range: 0.005}}
  - kind: primitive
    name: table
    shape: {box: [0.6, 0.8, 0.55], colour: [0.62, 0.48, 0.33, 1]}
    pose: {position: [0.66, 0.55, 0.275]}       # on the robot's left: top at 0.55 m
  - kind: primitive
    name: shelf
    shape: {box: [0.26, 0.30, 0.36], colour: [0.35, 0.45, 0.60, 1]}
    pose:
      position: [{nominal: 0.52, range: 0.03}, {nominal: 0.56, range: 0.03},
                 {nominal: 0.72, range: 0.02}]   # top 0.88-0.92 m: above the chest's top
      yaw_deg: {nominal: 0.0, range: 8.0}
  - kind: placeable
    name: bottle                               # stands behind the mug, nearer the shelf: the
    radius: {nominal: 0.026, range: 0.003}     # arm must not knock it over (the mug's
    height: {nominal: 0.20, range: 0.02}       # knocked_over measure watches it)
    colour: [0.2, 0.6, 0.3, 1.0]
    mass: 0.4
    pose:
      position: [{nominal: 0.70, range: 0.03}, {nominal: 0.40, range: 0.04}, 0.55]
    settle_s: 0.2
  - kind: placeable
    name: mug
    radius: {nominal: 0.030, range: 0.004}     # m: 5.2-6.8 cm across (the hand opens 8 cm)
    height: {nominal: 0.10, range: 0.015}
    mass: 0.25
    pose:
      position: [{nominal: 0.52, range: 0.04}, {nominal: 0.26, range: 0.04}, 0.55]
    target_on: shelf
    settle_s: 0.3
  - kind: camera
    name: head
    width: 640
    height: 480
    vertical_fov_deg: 55.0
    position: [0.0, 0.60, 1.60]
    look_at: [0.75, 0.05, 0.45]
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
