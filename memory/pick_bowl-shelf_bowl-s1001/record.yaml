id: pick_bowl-shelf_bowl-s1001
task: pick up the bowl
category: bowl
source: robot
image:
  size: [75, 103]
  K:
  - [579.411255, 0.0, 142.5]
  - [0.0, 579.411255, 25.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [177, 214]
  depth: true
contact_px: [64.71, 52.01]
trajectory_px:
- [64.71, 52.01]
- [63.88, 46.17]
- [63.03, 40.21]
- [62.17, 34.13]
- [61.28, 27.91]
- [60.38, 21.57]
- [59.46, 15.08]
- [58.52, 8.46]
direction_px: [-0.14067, -0.99006]
T_world_obj:
- [0.936244, 0.351351, 0.0, 0.5331]
- [-0.351351, 0.936244, 0.0, -0.1622]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.0035, 0.0564, 0.0443]
trajectory_obj:
- [-0.0035, 0.0564, 0.0443]
- [-0.0035, 0.0563, 0.0614]
- [-0.0035, 0.0563, 0.0785]
- [-0.0035, 0.0562, 0.0957]
- [-0.0034, 0.0561, 0.1128]
- [-0.0034, 0.056, 0.1299]
- [-0.0034, 0.056, 0.147]
- [-0.0033, 0.0559, 0.1641]
motion: {joint: free, amount: 0.1198, height_m: 0.056, radius_m: 0.056, grasp_share: 0.791, grasp: rim,
  azimuth_deg: -90.05, below_top_m: 0.0117}
provenance: {world: worlds/shelf_bowl.yaml, tree: trees/pick_bowl.yaml, seed: 1001, commit: 29395fc, outcome: success,
  mask: the perceived cylinder}
