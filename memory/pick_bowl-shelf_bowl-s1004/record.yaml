id: pick_bowl-shelf_bowl-s1004
task: pick up the bowl
category: bowl
source: robot
image:
  size: [87, 108]
  K:
  - [579.411255, 0.0, 172.5]
  - [0.0, 579.411255, 2.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [147, 237]
  depth: true
contact_px: [20.52, 51.99]
trajectory_px:
- [20.52, 51.99]
- [18.86, 46.14]
- [17.17, 40.16]
- [15.44, 34.05]
- [13.67, 27.81]
- [11.87, 21.43]
- [10.02, 14.9]
- [8.13, 8.22]
direction_px: [-0.27236, -0.9622]
T_world_obj:
- [0.95473, 0.297474, 0.0, 0.5737]
- [-0.297474, 0.95473, 0.0, -0.2237]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.033, -0.0476, 0.0541]
trajectory_obj:
- [-0.033, -0.0476, 0.0541]
- [-0.033, -0.0477, 0.0712]
- [-0.0329, -0.0478, 0.0882]
- [-0.0328, -0.0478, 0.1052]
- [-0.0328, -0.0479, 0.1222]
- [-0.0327, -0.048, 0.1392]
- [-0.0327, -0.048, 0.1563]
- [-0.0326, -0.0481, 0.1733]
motion: {joint: free, amount: 0.1191, height_m: 0.0656, radius_m: 0.0579, grasp_share: 0.8252, grasp: rim,
  azimuth_deg: 59.26, below_top_m: 0.0115}
provenance: {world: worlds/shelf_bowl.yaml, tree: trees/pick_bowl.yaml, seed: 1004, commit: 29395fc, outcome: success,
  mask: the perceived cylinder}
