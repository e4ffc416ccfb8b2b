id: pick_bowl-shelf_bowl-s1005
task: pick up the bowl
category: bowl
source: robot
image:
  size: [87, 116]
  K:
  - [579.411255, 0.0, 163.5]
  - [0.0, 579.411255, 2.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [156, 237]
  depth: true
contact_px: [71.22, 51.99]
trajectory_px:
- [71.22, 51.99]
- [70.18, 46.15]
- [69.12, 40.19]
- [68.04, 34.09]
- [66.94, 27.86]
- [65.81, 21.49]
- [64.65, 14.98]
- [63.47, 8.32]
direction_px: [-0.17467, -0.98463]
T_world_obj:
- [0.95312, 0.302593, 0.0, 0.5979]
- [-0.302593, 0.95312, 0.0, -0.2271]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.0292, 0.0584, 0.0454]
trajectory_obj:
- [-0.0292, 0.0584, 0.0454]
- [-0.0292, 0.0583, 0.0625]
- [-0.0293, 0.0582, 0.0796]
- [-0.0293, 0.0581, 0.0966]
- [-0.0293, 0.058, 0.1137]
- [-0.0294, 0.0579, 0.1308]
- [-0.0294, 0.0578, 0.1479]
- [-0.0294, 0.0577, 0.165]
motion: {joint: free, amount: 0.1196, height_m: 0.0572, radius_m: 0.065, grasp_share: 0.7937, grasp: rim,
  azimuth_deg: -60.29, below_top_m: 0.0118}
provenance: {world: worlds/shelf_bowl.yaml, tree: trees/pick_bowl.yaml, seed: 1005, commit: 29395fc, outcome: success,
  mask: the perceived cylinder}
