# The door world: a pedestal-mounted Franka Panda facing a hinged door with a lever handle.
# Ranges are uniform and centred on `nominal`; the seed draws one value from each.
world: door
backend: pybullet
physics:
  rate_hz: 240
  gravity: -9.81
robot:
  model: franka_panda            # franka_panda/panda.urdf from pybullet_data
  base: {position: [0.0, 0.0, 0.6], yaw_deg: 0.0}
  pedestal: {size: [0.3, 0.3, 0.6]}
  named_configs:
    home: [0.0, -1.0, 0.0, -2.7, 0.0, 1.75, 0.785]   # tucked: clear of a door swung open
door:
  width: 0.80
  height: 2.00
  thickness: 0.04
  hinge_side: left               # left or right, as seen from the robot (left = +y)
  distance: {nominal: 0.75, range: 0.10}     # m, robot base to the door's front face along x
  lateral: {nominal: 0.0, range: 0.05}       # m, door centre along y
  yaw_deg: {nominal: 0.0, range: 15.0}       # rotation of the door about the vertical
  handle_height: {nominal: 1.00, range: 0.08}  # m above the floor
  handle:
    type: lever
    length: 0.12                 # bar length from the pivot
    radius: 0.011
    standoff: 0.06               # pivot axis length from door face to bar centre
    inset: 0.08                  # pivot distance from the free edge of the door
    spring_stiffness: 1.5        # N m / rad, pulls the lever back to horizontal
    max_angle_deg: 60
    latch_threshold_deg: 25      # the latch releases once the lever is turned this far
  hinge_friction: 0.8            # N m, resisting torque once unlatched
camera:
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
    depth_sigma_at_1m: 0.0015    # m; grows with the square of the distance
    depth_quantum_at_1m: 0.001   # m; grows with the square of the distance
    dropout_edge_px: 1           # missing returns next to depth discontinuities
