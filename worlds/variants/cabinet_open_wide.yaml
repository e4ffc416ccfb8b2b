# A variant of worlds/cabinet_open.yaml written only in YAML, wider than the closing was
# tuned on: the cabinet placed +-6 cm / +-8 cm, turned +-14 deg and scaled +-10 %, its door
# left open 40-90 deg (the shipped world: +-4 / +-5 cm, +-8 deg, +-5 %, 50-80 deg).  Then as
# the shipped world: the camera must find the door turned away from the robot and
# measure it against the cabinet's front.  The cabinet's frame: origin on the floor at the
# centre of the carcass's front, x into it, y to the robot's left, z up; the door hangs 2 cm
# in front of the carcass.  Written hinged on the robot's left (+y); the seed mirrors it
# (`mirror`) to hinge it on the right half of the time, and draws the cabinet's place, yaw
# and size (scale), the hinge's friction and the handle (a vertical bar or a knob).
world: cabinet_open_wide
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
    name: cabinet
    base:
      position: [{nominal: 0.80, range: 0.06}, {nominal: 0.0, range: 0.08}, 0.0]
      yaw_deg: {nominal: 0.0, range: 14.0}
    scale: {nominal: 1.0, range: 0.10}
    mirror: {one_of: [false, true]}
    body:                                  # sides, back, top, plinth, a shelf
      - {box: [0.45, 0.02, 0.76], at: [0.225, 0.24, 0.38], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.45, 0.02, 0.76], at: [0.225, -0.24, 0.38], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.02, 0.46, 0.76], at: [0.44, 0.0, 0.38], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.45, 0.46, 0.02], at: [0.225, 0.0, 0.75], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.45, 0.46, 0.08], at: [0.225, 0.0, 0.04], colour: [0.85, 0.85, 0.80, 1]}
      - {box: [0.42, 0.46, 0.015], at: [0.23, 0.0, 0.40], colour: [0.85, 0.85, 0.80, 1]}
    parts:
      - name: door
        joint: revolute
        origin: [0.0, 0.245, 0.085]        # the hinge: the door's left edge, its back face
        axis: [0.0, 0.0, -1.0]             # positive = opening toward the robot
        limits: [0, 110]                   # deg
        initial: {nominal: 65, range: 25}  # deg: left open this far
        damping: 0.05                      # N m s/rad
        friction: {nominal: 0.3, range: 0.2}   # N m the hinge resists with
        mass: 2.5
        shapes:
          - {box: [0.02, 0.49, 0.665], at: [-0.01, -0.245, 0.3325], colour: [0.45, 0.55, 0.62, 1]}
        handles:
          - {name: pull, type: {one_of: [bar, knob]}, along: z, at: [-0.02, -0.43, 0.47],
             length: {nominal: 0.14, range: 0.03}, radius: {nominal: 0.012, range: 0.002},
             standoff: {nominal: 0.045, range: 0.005}}
  - kind: camera
    name: head
    width: 640
    height: 480
    position: [0.0, 0.55, 1.45]            # beside the arm's shoulder
    look_at: [0.78, 0.0, 0.40]
    views:                                 # the side the open door faces sees its handle
      left: {position: [0.0, 0.55, 1.45], look_at: [0.78, 0.0, 0.40]}
      right: {position: [0.0, -0.55, 1.45], look_at: [0.78, 0.0, 0.40]}
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
