# The feeding world on the thesis' robot: a Kinova JACO2 (6 DoF, two fingers, j2s6s200) fixed to
# the right side of the user's own wheelchair, the user seated in it facing a table with a bowl
# of food, a spoon leaning in the bowl, a pen and a marker.  The user's mouth is then close to
# the arm's base (about 0.6 m from it, beside and above it).  Entities are built in order;
# randomised numbers {nominal, range} are drawn uniformly in nominal +- range, once per seed,
# in the order they are written.  The food is `count` free rigid spheres.
world: feeding_jaco
backend: pybullet
physics:
  rate_hz: 240
  gravity: -9.81
  solver_iterations: 20   # bullet's default 50 costs 6 ms a step with a bowl of food
  settle_s: 1.5           # the food and the spoon come to rest before anything looks
limits:                   # the JACO2's joints are slow (0.6-0.8 rad/s): three bites take
  sim_s: 900              # 240-300 s of sim time here (60 s on the Panda), a longer meal more
  wall_s: 1800
entities:
  - kind: robot
    name: arm
    description: kinova_jaco2          # example-robot-data's j2s6s200, fingers actuated
    mount:                             # the arm on the user's own wheelchair, right of the seat
      wheelchair: {seat_centre: [-0.10, 0.33], seat_height: 0.50}
    base: {position: [0.0, 0.0, 0.72], yaw_deg: 0.0}   # at the armrest: the mouth is in reach from above
    named_configs:
      home: [1.57, 3.6, 5.9, 3.14, 2.0, -4.71]   # tucked: the hand up by the shoulder
  - {kind: table, name: table, centre: [0.62, 0.10], size: [0.60, 1.0], height: 0.72}
  - kind: bowl
    name: bowl
    table: table
    x: {nominal: 0.52, range: 0.06}          # m, base centre on the table
    y: {nominal: 0.0, range: 0.06}
    radius: {nominal: 0.075, range: 0.008}   # m, rim radius
    height: {nominal: 0.05, range: 0.006}    # m
  - kind: spoon
    name: spoon
    bowl: bowl
    azimuth_deg: {nominal: 180.0, range: 35.0}   # bowl centre -> handle end; 180 = toward the robot
    handle_length: {nominal: 0.13, range: 0.01}
    handle_radius: {nominal: 0.0055, range: 0.0005}
    settle_s: 0.3                                # the spoon settles in the empty bowl
  - {kind: food, name: food, container: bowl, count: 72, radius: 0.0075, mass: 0.0022,
     settle_s: 1.0}   # diced food: 15 mm pieces of 2.2 g, ~3 layers, poured over the spoon
  - kind: user
    name: user
    spoon: spoon
    food: food
    head_x: {nominal: -0.12, range: 0.03}        # m, head centre: over the wheelchair's seat
    head_y: {nominal: 0.31, range: 0.03}
    mouth_height: {nominal: 1.08, range: 0.03}   # m above the floor: seated in the wheelchair
    face_yaw_deg: {nominal: 0.0, range: 10.0}    # 0 = facing +x, toward the table
    head_radius: 0.09
    mouth_region: {depth: 0.06, half_width: 0.03, half_height: 0.025}  # m, in front of the lips
    bite_delay_s: 0.8     # the user takes the bite once the spoon has rested this long
    done_delay_s: 1.0     # ... and says "done" this long after
    says_done: true
  - {kind: distractor, name: pen, rod: pen, length: {nominal: 0.14, range: 0.01},
     table: table, bowl: bowl, spoon: spoon}
  - {kind: distractor, name: marker, rod: marker, length: {nominal: 0.13, range: 0.01},
     table: table, bowl: bowl, spoon: spoon}
  - {kind: bite_scorer, name: feeding, bowl: bowl, spoon: spoon, food: food, user: user}
  - kind: camera
    name: head
    model: primesense
    width: 640
    height: 480
    vertical_fov_deg: 45.0
    position: [0.10, -0.50, 1.40]     # on the robot's right, clear of the arm's shadow
    look_at: [0.52, 0.0, 0.75]
    near: 0.3
    far: 4.0
    views:
      table: {position: [0.10, -0.50, 1.40], look_at: [0.52, 0.0, 0.75]}
      user: {position: [0.55, 0.10, 1.40], look_at: [-0.04, 0.31, 1.06]}   # the face, from the table
      scoop: {position: [0.58, -0.42, 1.22], look_at: [0.52, 0.02, 0.86]}   # into the lifted spoon, clear of the arm
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
