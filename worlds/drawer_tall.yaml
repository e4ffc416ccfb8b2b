# The two-drawer chest of worlds/drawer.yaml standing on a 30 cm stand (a dresser): its bottom
# drawer's handle at ~0.6 m, where the pedestal-mounted arm can pull it (in worlds/drawer.yaml
# the bottom knob at 0.30 m is out of reach).  For trees/open_bottom_drawer.yaml.
# The chest's frame: origin 30 cm above the floor at the centre of its front face, x into the chest,
# y to the robot's left, z up; its front faces the robot (-x).  The seed draws the chest's
# place and yaw, its size (scale), each drawer's runner friction and handle (bar or knob,
# its length and standoff).  The links of one object do not collide with each other, so a
# drawer slides through its carcass on its joint alone.
world: drawer_tall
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
    base:
      position: [{nominal: 0.80, range: 0.05}, {nominal: 0.0, range: 0.06}, 0.30]  # pulled
      #   out 30 cm, a drawer of a chest nearer than ~0.72 m brings the forearm onto the pedestal
      yaw_deg: {nominal: 0.0, range: 10.0}
    scale: {nominal: 1.0, range: 0.06}
    body:                                  # the carcass: sides, back, top, plinth, divider
      - {box: [0.45, 0.46, 0.30], at: [0.225, 0.0, -0.15], colour: [0.40, 0.30, 0.22, 1]}  # legs' stand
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
  - kind: camera
    name: head
    width: 640
    height: 480
    position: [0.0, 0.55, 1.45]        # beside the arm's shoulder: the arm at home hides
    look_at: [0.80, 0.0, 0.70]         # nothing of the chest
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
