# The JACO2 door world with the door 0.35 m further away (1.10 +- 0.10 m instead of 0.75): out
# of the arm's reach from where the wheelchair stands, so the door tree first finds the grasp
# check failing for reach, then searches a base placement (isBasePlacementPossible), drives
# the wheelchair there (moveBase) and tries again.  Otherwise as worlds/door_jaco.yaml (same
# draws: a seed gives the same door, 0.35 m further).  The wheelchair drives: a
# differential-drive base, slow (0.15 m/s, 20 deg/s), and a placement is searched within
# 0.6 m and 20 deg of where it stands, keeping 5 cm from the door (and its swing).  The head
# camera rides on the wheelchair (after the drive, the arm on the chair would hide the handle
# from a camera left standing in the room).
world: door_jaco_far
backend: pybullet
physics:
  rate_hz: 240
  gravity: -9.81
entities:
  - kind: robot
    name: arm
    description: kinova_jaco2          # example-robot-data's j2s6s200, fingers actuated
    mount:
      wheelchair:
        seat_centre: [-0.20, 0.33]       # the seat on the arm's left
        seat_height: 0.50
        drive:                           # it drives (without this section it stands braked)
          model: differential            # turns on the spot, drives along its heading
          max_speed: 0.15                # m/s
          max_yaw_rate: 20               # deg/s
          max_accel: 0.3                 # m/s^2
          search_radius: 0.6             # m: base placements searched this far from here
          search_yaw: 20                 # deg
          samples: 48
          clearance: 0.05                # m from every perceived obstacle
          region: {x: [-0.5, 1.0], y: [-1.0, 1.0]}   # where on the floor it may stand
          carries_cameras: true          # the head camera is on the wheelchair: it moves along
    base: {position: [0.0, 0.0, 0.6], yaw_deg: 0.0}
    named_configs:
      home: [1.57, 3.6, 5.9, 3.14, 2.0, -4.71]   # tucked: the hand up by the shoulder

  # The door (0.80 x 2.00 x 0.04 m, hinge on the robot's left = +y), in its frame: origin on
  # the floor at the centre of the door's front face, x into the door, y to the robot's left.
  - kind: articulated
    name: door
    base:
      position: [{nominal: 1.10, range: 0.10}, {nominal: 0.0, range: 0.05}, 0.0]  # front face
      yaw_deg: {nominal: 0.0, range: 15.0}
    body:                              # the frame: two posts and a lintel, 2 cm behind the face
      - {box: [0.05, 0.05, 2.055], at: [0.045, 0.43, 1.0275], colour: [0.92, 0.92, 0.88, 1]}
      - {box: [0.05, 0.05, 2.055], at: [0.045, -0.43, 1.0275], colour: [0.92, 0.92, 0.88, 1]}
      - {box: [0.05, 0.91, 0.05], at: [0.045, 0.0, 2.03], colour: [0.92, 0.92, 0.88, 1]}
    parts:
      - name: door                     # the panel, pulled open toward the robot
        joint: revolute
        origin: [0.0, 0.40, 0.0]       # the hinge, at the door's left edge
        axis: [0.0, 0.0, -1.0]         # positive = opening
        limits: [0, 100]               # deg
        damping: 0.05
        friction: 0.8                  # N m, resisting torque once unlatched
        latch: {handle: handle, release_deg: 25, relatch_below: 1.0, hold: 500}
        mass: 8.0
        shapes:
          - {box: [0.04, 0.80, 1.99], at: [0.02, -0.40, 1.005], colour: [0.62, 0.45, 0.30, 1]}
        handles:
          - name: handle
            type: lever
            at: [0.0, -0.72, {nominal: 1.00, range: 0.08}]   # 8 cm from the free edge; height
            direction: 1               # the free end points toward +y (the hinge side)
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
