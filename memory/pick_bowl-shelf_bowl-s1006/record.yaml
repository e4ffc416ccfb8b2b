id: pick_bowl-shelf_bowl-s1006
task: pick up the bowl
category: bowl
source: robot
image:
  size: [93, 102]
  K:
  - [579.411255, 0.0, 149.5]
  - [0.0, 579.411255, 2.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [170, 237]
  depth: true
contact_px: [18.8, 51.05]
trajectory_px:
- [18.8, 51.05]
- [17.41, 45.24]
- [15.99, 39.3]
- [14.54, 33.23]
- [13.06, 27.02]
- [11.54, 20.68]
- [9.99, 14.19]
- [8.41, 7.56]
direction_px: [-0.23247, -0.9726]
T_world_obj:
- [0.934138, 0.356911, 0.0, 0.5915]
- [-0.356911, 0.934138, 0.0, -0.1793]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.0291, -0.0579, 0.0473]
trajectory_obj:
- [-0.0291, -0.0579, 0.0473]
- [-0.029, -0.0579, 0.0644]
- [-0.0289, -0.0579, 0.0815]
- [-0.0288, -0.0579, 0.0986]
- [-0.0287, -0.0579, 0.1156]
- [-0.0286, -0.058, 0.1327]
- [-0.0284, -0.058, 0.1498]
- [-0.0283, -0.058, 0.1669]
motion: {joint: free, amount: 0.1196, height_m: 0.0591, radius_m: 0.0644, grasp_share: 0.8002, grasp: rim,
  azimuth_deg: 59.27, below_top_m: 0.0118}
provenance: {world: worlds/shelf_bowl.yaml, tree: trees/pick_bowl.yaml, seed: 1006, commit: 29395fc, outcome: success,
  mask: the perceived cylinder}
