id: pick_bowl-shelf_bowl-s1002
task: pick up the bowl
category: bowl
source: robot
image:
  size: [89, 116]
  K:
  - [579.411255, 0.0, 158.5]
  - [0.0, 579.411255, 7.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [161, 232]
  depth: true
contact_px: [72.26, 51.87]
trajectory_px:
- [72.26, 51.87]
- [71.34, 45.99]
- [70.4, 39.99]
- [69.43, 33.85]
- [68.45, 27.58]
- [67.45, 21.17]
- [66.42, 14.62]
- [65.37, 7.92]
direction_px: [-0.15485, -0.98794]
T_world_obj:
- [0.947695, 0.319177, 0.0, 0.5966]
- [-0.319177, 0.947695, 0.0, -0.2131]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.0326, 0.0587, 0.0472]
trajectory_obj:
- [-0.0326, 0.0587, 0.0472]
- [-0.0325, 0.0587, 0.0644]
- [-0.0325, 0.0587, 0.0816]
- [-0.0325, 0.0587, 0.0988]
- [-0.0325, 0.0587, 0.1159]
- [-0.0324, 0.0586, 0.1331]
- [-0.0324, 0.0586, 0.1503]
- [-0.0324, 0.0586, 0.1675]
motion: {joint: free, amount: 0.1202, height_m: 0.0592, radius_m: 0.067, grasp_share: 0.7981, grasp: rim,
  azimuth_deg: -59.95, below_top_m: 0.012}
provenance: {world: worlds/shelf_bowl.yaml, tree: trees/pick_bowl.yaml, seed: 1002, commit: 29395fc, outcome: success,
  mask: the perceived cylinder}
