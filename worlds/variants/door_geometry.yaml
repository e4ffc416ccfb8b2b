# A variant of worlds/door.yaml written only in YAML (issue 21): another door -- 0.90 m wide and
# 5 cm thick, a shorter lever (9 cm) and a latch that lets go later (35 deg of lever turn).
world: door_geometry
backend: pybullet
physics: {rate_hz: 240, gravity: -9.81}
entities:
- kind: robot
  name: arm
  description: franka_panda
  mount:
    pedestal:
      size: [0.3, 0.3, 0.6]
  base:
    position: [0.0, 0.0, 0.6]
    yaw_deg: 0.0
  named_configs:
    home: [0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785]
- kind: articulated
  name: door
  base:
    position:
    - {nominal: 0.75, range: 0.1}
    - {nominal: 0.0, range: 0.05}
    - 0.0
    yaw_deg: {nominal: 0.0, range: 15.0}
  body:
  - box: [0.05, 0.05, 2.055]
    at: [0.05, 0.48, 1.0275]
    colour: [0.92, 0.92, 0.88, 1]
  - box: [0.05, 0.05, 2.055]
    at: [0.05, -0.48, 1.0275]
    colour: [0.92, 0.92, 0.88, 1]
  - box: [0.05, 1.01, 0.05]
    at: [0.05, 0.0, 2.03]
    colour: [0.92, 0.92, 0.88, 1]
  parts:
  - name: door
    joint: revolute
    origin: [0.0, 0.45, 0.0]
    axis: [0.0, 0.0, -1.0]
    limits: [0, 100]
    damping: 0.05
    friction: 0.8
    latch: {handle: handle, release_deg: 35, relatch_below: 1.0, hold: 500}
    mass: 8.0
    shapes:
    - box: [0.05, 0.9, 1.99]
      at: [0.025, -0.45, 1.005]
      colour: [0.62, 0.45, 0.3, 1]
    handles:
    - name: handle
      type: lever
      at:
      - 0.0
      - -0.82
      - {nominal: 1.0, range: 0.08}
      direction: 1
      length: 0.09
      radius: 0.011
      standoff: 0.06
      joint:
        limits_deg: [0, 60]
        damping: 0.001
        spring: {stiffness: 1.5, preload: 0.15, damping: 0.03}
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
  noise: {depth_sigma_at_1m: 0.0015, depth_quantum_at_1m: 0.001, dropout_edge_px: 1}
