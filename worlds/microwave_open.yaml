# The microwave of worlds/microwave.yaml with its door left open 50-80 deg (the task: close
# it), written in YAML alone: a box with a control panel on its right and a door hinged on its
# left (the robot's left, +y), with a vertical bar near its free edge.  The microwave's frame: origin at the centre of the
# bottom edge of the body's front, x into it, y to the robot's left, z up; the door hangs
# 2 cm in front of the body.  The seed draws the oven's place on the counter and its yaw,
# its size (scale), the hinge's friction and the bar's length and standoff.
world: microwave_open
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
    shape: {box: [0.60, 1.00, 0.45], colour: [0.75, 0.72, 0.66, 1]}
    pose: {position: [0.92, 0.0, 0.225]}      # its front edge 10 cm before the oven
  - kind: articulated
    name: microwave
    base:
      position: [{nominal: 0.74, range: 0.03}, {nominal: 0.0, range: 0.05}, 0.45]
      yaw_deg: {nominal: 0.0, range: 8.0}
    scale: {nominal: 1.0, range: 0.05}
    body:
      - {box: [0.35, 0.45, 0.28], at: [0.175, 0.0, 0.14], colour: [0.85, 0.85, 0.85, 1]}
    parts:
      - name: door
        joint: revolute
        origin: [0.0, 0.225, 0.01]         # the hinge: the door's left edge, its back face
        axis: [0.0, 0.0, -1.0]             # positive = opening toward the robot
        limits: [0, 110]                   # deg
        initial: {nominal: 65, range: 15}  # deg: left open this far
        damping: 0.03                      # N m s/rad
        friction: {nominal: 0.15, range: 0.1}   # N m
        mass: 1.0
        shapes:
          - {box: [0.02, 0.33, 0.26], at: [-0.01, -0.165, 0.13], colour: [0.15, 0.15, 0.17, 1]}
        handles:
          - {name: pull, type: bar, along: z, at: [-0.02, -0.30, 0.13],
             length: {nominal: 0.14, range: 0.02}, radius: 0.011,
             standoff: {nominal: 0.045, range: 0.005}}
  - kind: camera
    name: head
    width: 640
    height: 480
    position: [0.0, 0.55, 1.45]            # beside the arm's shoulder
    look_at: [0.74, 0.0, 0.55]
    views:                                 # the side the open door faces sees its handle
      left: {position: [0.0, 0.55, 1.45], look_at: [0.74, 0.0, 0.55]}
      right: {position: [0.0, -0.55, 1.45], look_at: [0.74, 0.0, 0.55]}
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
