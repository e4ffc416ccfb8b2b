# A variant of worlds/door.yaml written only in YAML: the same door hinged on the robot's
# RIGHT (-y): hinge origin and handle mirrored, the joint axis and the lever's direction flipped.
# A world is a list of entities, built in order; each is checked by its kind's schema.
# Randomised numbers are {nominal, range}: uniform in nominal +- range, one draw per seed, in
# the order they are written.
world: door_right
backend: pybullet
physics:
  rate_hz: 240
  gravity: -9.81
entities:
  - kind: robot
    name: arm
    description: franka_panda          # franka_panda/panda.urdf from pybullet_data
    mount: {pedestal: {size: [0.3, 0.3, 0.6]}}
    base: {position: [0.0, 0.0, 0.6], yaw_deg: 0.0}
    named_configs:
      home: [0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785]   # tucked: clear of a door swung open

  # The door (0.80 x 2.00 x 0.04 m, hinge on the robot's right = -y), in its frame: origin on
  # the floor at the centre of the door's front face, x into the door, y to the robot's left.
  - kind: articulated
    name: door
    base:
      position: [{nominal: 0.75, range: 0.10}, {nominal: 0.0, range: 0.05}, 0.0]  # front face
      yaw_deg: {nominal: 0.0, range: 15.0}
    body:                              # the frame: two posts and a lintel, 2 cm behind the face
      - {box: [0.05, 0.05, 2.055], at: [0.045, 0.43, 1.0275], colour: [0.92, 0.92, 0.88, 1]}
      - {box: [0.05, 0.05, 2.055], at: [0.045, -0.43, 1.0275], colour: [0.92, 0.92, 0.88, 1]}
      - {box: [0.05, 0.91, 0.05], at: [0.045, 0.0, 2.03], colour: [0.92, 0.92, 0.88, 1]}
    parts:
      - name: door                     # the panel, pulled open toward the robot
        joint: revolute
        origin: [0.0, -0.40, 0.0]      # the hinge, at the door's right edge
        axis: [0.0, 0.0, 1.0]          # positive = opening
        limits: [0, 100]               # deg
        damping: 0.05
        friction: 0.8                  # N m, resisting torque once unlatched
        latch: {handle: handle, release_deg: 25, relatch_below: 1.0, hold: 500}
        mass: 8.0
        shapes:
          - {box: [0.04, 0.80, 1.99], at: [0.02, 0.40, 1.005], colour: [0.62, 0.45, 0.30, 1]}
        handles:
          - name: handle
            type: lever
            at: [0.0, 0.72, {nominal: 1.00, range: 0.08}]   # 8 cm from the free edge; height
            direction: -1              # the free end points toward -y (the hinge side)
            length: 0.12               # bar length from the pivot
            radius: 0.011
            standoff: 0.06             # pivot axis length from door face to bar centre
            joint:
              limits_deg: [0, 60]
              damping: 0.001
              spring: {stiffness: 1.5, preload: 0.15, damping: 0.03}   # back to horizontal

  - kind: camera
    name: head
    model: primesense
    width: 640
    height: 480
    vertical_fov_deg: 45.0
    position: [-0.35, 0.0, 1.55]
    look_at: [0.75, 0.0, 0.95]
    near: 0.3
    far: 4.0
    noise:
      depth_sigma_at_1m: 0.0015        # m; grows with the square of the distance
      depth_quantum_at_1m: 0.001       # m; grows with the square of the distance
      dropout_edge_px: 1               # missing returns next to depth discontinuities
