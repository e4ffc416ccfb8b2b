# Open the door: perceive the handle, grasp it, turn it past the latch, pull the door open,
# let go and go home.  The thesis (ch. 5.2.1) stopped after `turn`; `pull` and `release` go on.
task: open_door
description: Open a lever-handle door towards the robot by at least 20 degrees.
triggers: ["open the door", "open door", "please open the door", "door"]
domain: ../domains/adl.yaml
world: ../worlds/door.yaml
init: [Empty(gripper), At(gripper, home)]
tree:
  sequence:
    name: open door
    children:
      - retry:
          times: 3
          child: {skill: detect_handle, out: {handle: handle, door: door}}
      - skill: updatePlanningScene
        in: {door: door, handle: handle}
      - action: grasp(handle, gripper, home, pose2, traj1)
      - action: turn(handle, gripper, pose2, pose3, traj2, 45)
      - action: pull(door, handle, gripper, pose3, pose4, traj3, 25)
      - action: returnHandle(handle, gripper, pose4, pose5, traj4)
      - action: release(handle, gripper, pose5, pose6, traj5)
      - action: moveTo(gripper, pose6, home, traj6)
