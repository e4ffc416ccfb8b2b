id: pick_bowl-shelf_bowl-s1003
task: pick up the bowl
category: bowl
source: robot
image:
  size: [94, 118]
  K:
  - [579.411255, 0.0, 180.5]
  - [0.0, 579.411255, 22.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [139, 217]
  depth: true
contact_px: [74.64, 52.57]
trajectory_px:
- [74.64, 52.57]
- [73.58, 46.65]
- [72.49, 40.6]
- [71.39, 34.43]
- [70.26, 28.13]
- [69.1, 21.69]
- [67.92, 15.12]
- [66.72, 8.39]
direction_px: [-0.17644, -0.98431]
T_world_obj:
- [0.960429, 0.278524, 0.0, 0.54]
- [-0.278524, 0.960429, 0.0, -0.2296]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.027, 0.063, 0.0513]
trajectory_obj:
- [-0.027, 0.063, 0.0513]
- [-0.027, 0.0631, 0.0684]
- [-0.0271, 0.0631, 0.0855]
- [-0.0271, 0.0632, 0.1026]
- [-0.0272, 0.0633, 0.1197]
- [-0.0272, 0.0634, 0.1368]
- [-0.0273, 0.0634, 0.1539]
- [-0.0273, 0.0635, 0.1709]
motion: {joint: free, amount: 0.1196, height_m: 0.0631, radius_m: 0.069, grasp_share: 0.8137, grasp: rim,
  azimuth_deg: -59.95, below_top_m: 0.0118}
provenance: {world: worlds/shelf_bowl.yaml, tree: trees/pick_bowl.yaml, seed: 1003, commit: 29395fc, outcome: success,
  mask: the perceived cylinder}
