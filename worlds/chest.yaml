# A one-drawer chest in front of the arm: a new articulated object written as YAML alone (no
# Python).  The chest's frame: origin on the floor at the centre of its front face, x into the
# chest, y to the robot's left, z up; its front faces the robot (-x).
world: chest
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
      position: [{nominal: 0.70, range: 0.05}, {nominal: 0.0, range: 0.05}, 0.0]
      yaw_deg: {nominal: 0.0, range: 10.0}
    body:                                  # the carcass, open in front above the lower block
      - {box: [0.45, 0.02, 0.50], at: [0.225, 0.24, 0.25], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.45, 0.02, 0.50], at: [0.225, -0.24, 0.25], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.02, 0.46, 0.50], at: [0.44, 0.0, 0.25], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.45, 0.46, 0.02], at: [0.225, 0.0, 0.49], colour: [0.55, 0.40, 0.28, 1]}
      - {box: [0.45, 0.46, 0.29], at: [0.225, 0.0, 0.145], colour: [0.55, 0.40, 0.28, 1]}
    parts:
      - name: drawer
        joint: prismatic
        origin: [0.0, 0.0, 0.29]           # front-face plane, on the drawer's runners
        axis: [-1.0, 0.0, 0.0]             # positive = pulled out, toward the robot
        limits: [0.0, 0.35]                # m of travel
        damping: 1.0                       # N s/m
        friction: {nominal: 3.0, range: 1.0}   # N the runners resist with
        mass: 2.0
        shapes:
          - {box: [0.02, 0.45, 0.18], at: [0.01, 0.0, 0.095], colour: [0.70, 0.55, 0.38, 1]}
          - {box: [0.40, 0.42, 0.01], at: [0.22, 0.0, 0.006]}
          - {box: [0.40, 0.01, 0.10], at: [0.22, 0.205, 0.055]}
          - {box: [0.40, 0.01, 0.10], at: [0.22, -0.205, 0.055]}
          - {box: [0.01, 0.42, 0.10], at: [0.415, 0.0, 0.055]}
        handles:
          - {name: pull, type: bar, along: y, at: [0.0, 0.0, 0.095], length: 0.12,
             radius: 0.008, standoff: 0.035}
  - kind: camera
    name: head
    width: 640
    height: 480
    position: [-0.35, 0.0, 1.55]
    look_at: [0.70, 0.0, 0.40]
