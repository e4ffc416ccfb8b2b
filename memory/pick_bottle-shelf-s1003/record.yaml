id: pick_bottle-shelf-s1003
task: pick up the bottle
category: bottle
source: robot
image:
  size: [48, 114]
  K:
  - [579.411255, 0.0, 11.5]
  - [0.0, 579.411255, 7.5]
  - [0.0, 0.0, 1.0]
  T_world_cam:
  - [0.581238, 0.565014, -0.585595, 1.3]
  - [0.813733, -0.403582, 0.418282, -0.45]
  - [-0.0, -0.719639, -0.694348, 1.45]
  - [0.0, 0.0, 0.0, 1.0]
  origin_px: [308, 232]
  depth: true
contact_px: [22.88, 59.1]
trajectory_px:
- [22.88, 59.1]
- [23.02, 52.78]
- [23.17, 46.32]
- [23.33, 39.7]
- [23.49, 32.93]
- [23.65, 26.0]
- [23.81, 18.9]
- [23.98, 11.62]
direction_px: [0.02324, -0.99973]
T_world_obj:
- [0.795978, 0.605326, 0.0, 0.7514]
- [-0.605326, 0.795978, 0.0, -0.0328]
- [0.0, -0.0, 1.0, 0.55]
- [0.0, 0.0, 0.0, 1.0]
contact_obj: [-0.0, -0.0001, 0.1057]
trajectory_obj:
- [-0.0, -0.0001, 0.1057]
- [-0.0, -0.0, 0.1228]
- [-0.0, -0.0, 0.14]
- [-0.0001, 0.0, 0.1571]
- [-0.0001, 0.0001, 0.1743]
- [-0.0001, 0.0001, 0.1914]
- [-0.0001, 0.0001, 0.2085]
- [-0.0001, 0.0001, 0.2257]
motion: {joint: free, amount: 0.1199, height_m: 0.2113, radius_m: 0.027, grasp_share: 0.5003}
provenance: {world: worlds/shelf.yaml, tree: trees/pick_bottle.yaml, seed: 1003, commit: 0abaf2f, outcome: success,
  mask: the perceived cylinder}
