id: pick_bottle-shelf-s1002
task: pick up the bottle
category: bottle
source: robot
image:
  size: [45, 110]
  K:
  - [579.411255, 0.0, 31.5]
  - [0.0, 579.411255, -2.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [288, 242]
  depth: true
contact_px: [22.64, 56.16]
trajectory_px:
- [22.64, 56.16]
- [22.56, 49.9]
- [22.47, 43.49]
- [22.38, 36.94]
- [22.29, 30.22]
- [22.2, 23.35]
- [22.11, 16.3]
- [22.01, 9.09]
direction_px: [-0.01348, -0.99991]
T_world_obj:
- [0.827139, 0.561998, 0.0, 0.7419]
- [-0.561998, 0.827139, 0.0, -0.0708]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [0.0, -0.0001, 0.1031]
trajectory_obj:
- [0.0, -0.0001, 0.1031]
- [0.0, -0.0, 0.1201]
- [0.0, 0.0, 0.1372]
- [-0.0, 0.0, 0.1543]
- [-0.0, 0.0001, 0.1713]
- [-0.0, 0.0001, 0.1884]
- [-0.0001, 0.0001, 0.2055]
- [-0.0001, 0.0002, 0.2225]
motion: {joint: free, amount: 0.1195, height_m: 0.2047, radius_m: 0.0249, grasp_share: 0.5035}
provenance: {world: worlds/shelf.yaml, tree: trees/pick_bottle.yaml, seed: 1002, commit: 0abaf2f, outcome: success,
  mask: the perceived cylinder}
