id: pick_bowl-shelf_bowl-s1000
task: pick up the bowl
category: bowl
source: robot
image:
  size: [97, 104]
  K:
  - [579.411255, 0.0, 170.5]
  - [0.0, 579.411255, -1.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [149, 241]
  depth: true
contact_px: [20.21, 51.72]
trajectory_px:
- [20.21, 51.72]
- [18.62, 45.88]
- [17.0, 39.91]
- [15.35, 33.81]
- [13.65, 27.57]
- [11.92, 21.2]
- [10.15, 14.67]
- [8.34, 8.0]
direction_px: [-0.26194, -0.96508]
T_world_obj:
- [0.952072, 0.305875, 0.0, 0.5869]
- [-0.305875, 0.952072, 0.0, -0.2209]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.0347, -0.0528, 0.0531]
trajectory_obj:
- [-0.0347, -0.0528, 0.0531]
- [-0.0346, -0.0527, 0.0701]
- [-0.0345, -0.0527, 0.0872]
- [-0.0344, -0.0526, 0.1042]
- [-0.0343, -0.0526, 0.1212]
- [-0.0342, -0.0526, 0.1383]
- [-0.0341, -0.0525, 0.1553]
- [-0.034, -0.0525, 0.1724]
motion: {joint: free, amount: 0.1193, height_m: 0.0646, radius_m: 0.0624, grasp_share: 0.8216, grasp: rim,
  azimuth_deg: 59.46, below_top_m: 0.0115}
provenance: {world: worlds/shelf_bowl.yaml, tree: trees/pick_bowl.yaml, seed: 1000, commit: 29395fc, outcome: success,
  mask: the perceived cylinder}
