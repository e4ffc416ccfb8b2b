id: pick_bowl-shelf_bowl-s1007
task: pick up the bowl
category: bowl
source: robot
image:
  size: [87, 97]
  K:
  - [579.411255, 0.0, 157.5]
  - [0.0, 579.411255, -3.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [162, 243]
  depth: true
contact_px: [18.86, 51.1]
trajectory_px:
- [18.86, 51.1]
- [17.36, 45.29]
- [15.82, 39.35]
- [14.25, 33.28]
- [12.64, 27.08]
- [11.0, 20.73]
- [9.33, 14.25]
- [7.61, 7.61]
direction_px: [-0.25048, -0.96812]
T_world_obj:
- [0.944382, 0.32885, 0.0, 0.5878]
- [-0.32885, 0.944382, 0.0, -0.202]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.0296, -0.0514, 0.0406]
trajectory_obj:
- [-0.0296, -0.0514, 0.0406]
- [-0.0296, -0.0514, 0.0578]
- [-0.0295, -0.0515, 0.075]
- [-0.0295, -0.0515, 0.0922]
- [-0.0294, -0.0516, 0.1094]
- [-0.0293, -0.0516, 0.1265]
- [-0.0293, -0.0517, 0.1437]
- [-0.0292, -0.0517, 0.1609]
motion: {joint: free, amount: 0.1203, height_m: 0.0527, radius_m: 0.0593, grasp_share: 0.7711, grasp: rim,
  azimuth_deg: 59.82, below_top_m: 0.0121}
provenance: {world: worlds/shelf_bowl.yaml, tree: trees/pick_bowl.yaml, seed: 1007, commit: 29395fc, outcome: success,
  mask: the perceived cylinder}
