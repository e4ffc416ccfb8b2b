# A variant of worlds/feeding.yaml written only in YAML (issue 21): small pieces -- 100 pieces of
# 10 mm (0.65 g) instead of 72 of 15 mm.
world: feeding_small
backend: pybullet
limits:                   # a whole meal (--set bites=N) takes 20-30 s of sim a bite
  sim_s: 1500.0
  wall_s: 5400.0
physics:
  rate_hz: 240
  gravity: -9.81
  solver_iterations: 20   # bullet's default 50 costs 6 ms a step with a bowl of food
  settle_s: 1.5           # the food and the spoon come to rest before anything looks
entities:
  - kind: robot
    name: arm
    description: franka_panda
    mount: {pedestal: {size: [0.3, 0.3, 0.6]}}
    base: {position: [0.0, 0.0, 0.6], yaw_deg: 0.0}
    named_configs:
      home: [0.0, -0.9, 0.0, -2.5, 0.0, 1.7, 0.785]
  - {kind: table, name: table, centre: [0.62, 0.0], size: [0.60, 1.0], height: 0.72}
  - kind: bowl
    name: bowl
    table: table
    x: {nominal: 0.52, range: 0.06}          # m, base centre on the table
    y: {nominal: -0.10, range: 0.06}
    radius: {nominal: 0.075, range: 0.008}   # m, rim radius
    height: {nominal: 0.05, range: 0.006}    # m
  - kind: spoon
    name: spoon
    bowl: bowl
    azimuth_deg: {nominal: 180.0, range: 35.0}   # bowl centre -> handle end; 180 = toward the robot
    handle_length: {nominal: 0.13, range: 0.01}
    handle_radius: {nominal: 0.0055, range: 0.0005}
    settle_s: 0.3                                # the spoon settles in the empty bowl
  - {kind: food, name: food, container: bowl, count: 100, radius: 0.005, mass: 0.00065,
     settle_s: 1.0}   # diced food: 15 mm pieces of 2.2 g, ~3 layers, poured over the spoon
  - kind: user
    name: user
    spoon: spoon
    food: food
    head_x: {nominal: 0.40, range: 0.04}         # m, head centre
    head_y: {nominal: 0.52, range: 0.04}
    mouth_height: {nominal: 1.15, range: 0.04}   # m above the floor: seated in a wheelchair
    face_yaw_deg: {nominal: -90.0, range: 10.0}  # -90 = facing -y, toward the robot's side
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
    position: [0.10, -0.60, 1.40]     # on the robot's right, clear of the arm's shadow
    look_at: [0.52, -0.10, 0.75]
    near: 0.3
    far: 4.0
    views:
      table: {position: [0.10, -0.60, 1.40], look_at: [0.52, -0.10, 0.75]}
      user: {position: [-0.30, -0.05, 1.45], look_at: [0.40, 0.50, 1.12]}
      scoop: {position: [0.58, -0.52, 1.22], look_at: [0.52, -0.08, 0.86]}   # into the lifted spoon, clear of the arm
    noise:
      depth_sigma_at_1m: 0.0015
      depth_quantum_at_1m: 0.001
      dropout_edge_px: 1
skill_params:   # the food as the robot is told it (a caregiver sets the food type): 10 mm pieces
  isFoodOnSpoon: {piece_m: 0.010}
  isFoodInBowl: {piece_radius_m: 0.005, empty_area_m2: 1.5e-4}
  isBowlEmpty: {piece_radius_m: 0.005, empty_area_m2: 1.5e-4}
